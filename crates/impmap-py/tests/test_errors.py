"""Wrong shapes, dtypes, NaNs, unknown methods and invalid gains raise clear exceptions:
ValueError subclasses that name the argument and the expected shape, or carry the core's (and
the CLI's) message."""

import numpy as np
import pytest

import impmap

ARM = impmap.fum_scara()
G = impmap.CartesianGains([10.0, 10.0], [100.0, 100.0], [100.0, 100.0])
Q = np.array([0.0, np.pi / 2])


def test_exception_hierarchy():
    for e in (impmap.ShapeError, impmap.NonFiniteError, impmap.GainError, impmap.ScenarioError, impmap.UrdfError):
        assert issubclass(e, impmap.ImpmapValueError) and issubclass(e, ValueError)
    assert issubclass(impmap.SingularityError, impmap.ImpmapRuntimeError)
    assert issubclass(impmap.ImpmapRuntimeError, RuntimeError)
    assert impmap.ShapeError.__module__ == "impmap"


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        (dict(q=np.zeros(3)), r"`q` must have shape \(2,\) or \(n, 2\); got shape \(3,\)"),
        (dict(q=np.zeros((4, 3))), r"`q` must have shape \(2,\) or \(n, 2\); got shape \(4, 3\)"),
        (dict(q=np.zeros((2, 2, 2))), r"`q` must have shape \(2,\) or \(n, 2\); got shape \(2, 2, 2\)"),
        (dict(qd=np.zeros(5)), r"`qd` must have shape \(2,\) or \(n, 2\)"),
        (dict(wrench=np.zeros(6)), r"`wrench` must have shape \(2,\) or \(n, 2\)"),
        (dict(q=np.zeros(2, dtype=np.int64)), r"`q` must be a float64 array of shape \(2,\) or \(n, 2\); got dtype int64"),
        (dict(q=np.zeros(2, dtype=np.float32)), r"`q` must be a float64 array .*got dtype float32"),
        (dict(q="0, 1"), r"`q` must be a float64 array .*got str"),
        (dict(q=np.zeros((3, 2)), qd=np.zeros((4, 2))), r"`qd` has 4 states but `q` has 3"),
    ],
)
def test_wrong_shapes_and_dtypes(kwargs, pattern):
    args = dict(q=Q, qd=None, wrench=None)
    args.update(kwargs)
    with pytest.raises(impmap.ShapeError, match=pattern):
        impmap.map_to_joint("smm", ARM, args["q"], args["qd"], args["wrench"], G)


@pytest.mark.parametrize("name", ["q", "qd", "wrench"])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_inputs(name, bad):
    args = dict(q=Q.copy(), qd=np.zeros(2), wrench=np.zeros(2))
    args[name][1] = bad
    with pytest.raises(impmap.NonFiniteError, match=f"`{name}` has a non-finite element .* at index 1"):
        impmap.map_to_joint("cct", ARM, args["q"], args["qd"], args["wrench"], G)
    batch = np.zeros((5, 2))
    batch[3, 0] = bad
    with pytest.raises(impmap.NonFiniteError, match=r"index \(3, 0\)"):
        impmap.map_to_joint("cct", ARM, batch, None, None, G)


@pytest.mark.parametrize("method", ["xyz", "", 3, None])
def test_unknown_method(method):
    with pytest.raises(impmap.ImpmapValueError, match='`method` must be one of "smm", "cct", "ldmm"'):
        impmap.map_to_joint(method, ARM, Q, None, None, G)


def test_method_names_are_case_insensitive():
    a = impmap.map_to_joint("LDMM", ARM, Q, None, None, G)
    b = impmap.map_to_joint("Ldmm", ARM, Q, None, None, G)
    assert np.array_equal(a.damping, b.damping)


def test_wrong_robot_and_gains_arguments():
    with pytest.raises(impmap.ShapeError, match="`robot` must be an impmap.Robot"):
        impmap.map_to_joint("smm", "scara", Q, None, None, G)
    with pytest.raises(impmap.ShapeError, match="`gains` must be an impmap.CartesianGains"):
        impmap.map_to_joint("smm", ARM, Q, None, None, {"mass": 1})
    g3 = impmap.CartesianGains([1.0] * 3, [1.0] * 3, [1.0] * 3)
    with pytest.raises(impmap.ShapeError, match="`gains` must be 2x2"):
        impmap.map_to_joint("smm", ARM, Q, None, None, g3)


@pytest.mark.parametrize(
    "mass, damping, stiffness, pattern",
    [
        ([1.0, 2.0], [1.0, 2.0, 3.0], [1.0, 1.0], r"`damping` must have shape \(2,\) or \(2, 2\)"),
        ([1.0] * 4, [1.0] * 4, [1.0] * 4, r"`mass` must have shape \(M,\) or \(M, M\) with M in"),
        ([[1.0, 2.0, 3.0]], [1.0], [1.0], r"`mass` must have shape"),
    ],
)
def test_gain_shapes(mass, damping, stiffness, pattern):
    with pytest.raises(impmap.ShapeError, match=pattern):
        impmap.CartesianGains(mass, damping, stiffness)


def test_gain_validation_message_is_the_clis(tmp_path, root, run_bin):
    text = (root / "scenarios" / "paper-simulation.toml").read_text()
    bad = text.replace("mass = [10.0, 10.0]", "mass = [-1.0, 10.0]")
    assert bad != text, "the canonical scenario's mass line changed; update this test"
    f = tmp_path / "bad.toml"
    f.write_text(bad)
    p = run_bin("check", str(f))
    assert p.returncode != 0
    with pytest.raises(impmap.GainError) as e:
        impmap.CartesianGains([-1.0, 10.0], [100.0, 100.0], [100.0, 100.0])
    msg = str(e.value)
    assert msg.startswith("`gains.mass`: the matrix is not positive definite")
    assert p.stderr.strip().endswith(msg), (p.stderr, msg)
    with pytest.raises(impmap.GainError, match="`gains.damping`: the matrix is not symmetric"):
        impmap.CartesianGains([1.0, 1.0], [[1.0, 0.5], [0.0, 1.0]], [1.0, 1.0])
    with pytest.raises(impmap.NonFiniteError, match="`stiffness` has a non-finite element"):
        impmap.CartesianGains([1.0, 1.0], [1.0, 1.0], [np.nan, 1.0])


def test_planar_arm_arguments():
    with pytest.raises(impmap.ImpmapValueError, match="link 2 has length -0.3"):
        impmap.PlanarArm([0.4, -0.3])
    with pytest.raises(impmap.ShapeError, match="1 <= n <= 7"):
        impmap.PlanarArm([0.1] * 8)
    assert impmap.PlanarArm([0.2, 0.2, 0.1]).dof == 3


def test_urdf_errors(tmp_path, root):
    with pytest.raises(impmap.UrdfError, match="cannot read the URDF file"):
        impmap.Robot.from_urdf(tmp_path / "missing.urdf", tip="tool0")
    with pytest.raises(impmap.UrdfError, match="nope"):
        impmap.Robot.from_urdf(root / "robots" / "ur5" / "ur5.urdf", tip="nope")
    with pytest.raises(impmap.ImpmapValueError, match='`task` must be "pose" or "position"'):
        impmap.Robot.from_urdf(root / "robots" / "ur5" / "ur5.urdf", tip="tool0", task="6d")


def test_scenario_errors(tmp_path):
    with pytest.raises(impmap.ScenarioError, match="missing.toml"):
        impmap.simulate(tmp_path / "missing.toml")
    with pytest.raises(impmap.ScenarioError, match="<dict>"):
        impmap.simulate({"robot": {"kind": "fum-scara"}})
    with pytest.raises(impmap.ShapeError, match="`scenario` must be a path"):
        impmap.simulate(42)


def test_controller_arguments():
    with pytest.raises(impmap.ImpmapValueError, match='"cic"'):
        impmap.Controller(ARM, "pid", G, Q)
    with pytest.raises(impmap.ImpmapValueError, match="planar 2R arm"):
        impmap.Controller(impmap.PlanarArm([0.3, 0.3, 0.2]), "ldmm", G, np.array([0.0, 1.0, 0.5]))
    with pytest.raises(impmap.ShapeError, match=r"`equilibrium` must have shape \(2,\)"):
        impmap.Controller(ARM, "ldmm", G, np.zeros(3))
    with pytest.raises(impmap.ImpmapValueError, match="cutoff_hz"):
        impmap.Controller(ARM, "ldmm", G, Q, cutoff_hz=-1.0)
    c = impmap.Controller(ARM, "ldmm", G, Q)
    with pytest.raises(impmap.ShapeError, match=r"`wrench` must have shape \(2,\)"):
        c.update(np.zeros(3), 1e-3)
