"""Mappings at random states: against the closed forms of the planar 2R arm (spec §3–§4),
written here in numpy from the math page, and against the Rust library through the binary's
``map --json`` and ``kinematics --json`` for a URDF chain."""

import json

import numpy as np
import pytest

import impmap

L1, L2 = 0.4, 0.3
RNG = np.random.default_rng(20261215)


def closed_form(q, qd, f):
    """X, J, J̇, K_g of the planar 2R arm, from the formulas of spec §4."""
    t1, t12 = q[0], q[0] + q[1]
    s1, c1, s12, c12 = np.sin(t1), np.cos(t1), np.sin(t12), np.cos(t12)
    x = np.array([L1 * c1 + L2 * c12, L1 * s1 + L2 * s12])
    j = np.array([[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12]])
    w1, w12 = qd[0], qd[0] + qd[1]
    jd = np.array(
        [
            [-L1 * c1 * w1 - L2 * c12 * w12, -L2 * c12 * w12],
            [-L1 * s1 * w1 - L2 * s12 * w12, -L2 * s12 * w12],
        ]
    )
    # K_g[i, k] = d(J^T f)_i / dq_k
    a = -(f[0] * (L1 * c1 + L2 * c12) + f[1] * (L1 * s1 + L2 * s12))
    b = -(f[0] * L2 * c12 + f[1] * L2 * s12)
    kg = np.array([[a, b], [b, b]])
    return x, j, jd, kg


def random_gains(m):
    """Symmetric positive definite mass, semi-definite damping and stiffness, full matrices."""
    def spd(scale):
        a = RNG.normal(size=(m, m))
        return scale * (a @ a.T + m * np.eye(m))

    return spd(5.0), spd(50.0), spd(100.0)


def expected(method, q, qd, f, mx, dx, kx):
    _, j, jd, kg = closed_form(q, qd, f)
    mass = j.T @ mx @ j
    damping = j.T @ dx @ j
    if method == "smm":
        k = j.T @ kx @ j
    elif method == "cct":
        k = j.T @ kx @ j + kg
    else:
        damping = damping + j.T @ mx @ jd
        k = j.T @ kx
    return mass, damping, k


def close(a, b, scale):
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * max(1.0, scale))


@pytest.mark.parametrize("method", ["smm", "cct", "ldmm"])
def test_planar_closed_forms_at_random_states(method):
    arm = impmap.fum_scara()
    for _ in range(200):
        q = RNG.uniform(-np.pi, np.pi, 2)
        qd = RNG.normal(size=2)
        f = RNG.normal(scale=20.0, size=2)
        mx, dx, kx = random_gains(2)
        gains = impmap.CartesianGains(mx, dx, kx)
        got = impmap.map_to_joint(method, arm, q, qd, f, gains)
        want = expected(method, q, qd, f, mx, dx, kx)
        for g, w in zip(got, want):
            close(g, w, np.abs(w).max())
        assert got.stiffness_kind == ("quasi" if method == "ldmm" else "joint")
        assert got.mass.flags["C_CONTIGUOUS"] and got.mass.dtype == np.float64


def test_kinematics_closed_form():
    arm = impmap.PlanarArm([L1, L2])
    for _ in range(100):
        q = RNG.uniform(-np.pi, np.pi, 2)
        qd = RNG.normal(size=2)
        f = RNG.normal(scale=20.0, size=2)
        k = arm.kinematics(q, qd, f)
        x, j, jd, kg = closed_form(q, qd, f)
        close(k.x, x, 1.0)
        close(k.j, j, 1.0)
        close(k.j_dot, jd, 1.0)
        close(k.k_g, kg, 20.0)
        assert k.rotation is None
        assert k.singularity_measure == pytest.approx(abs(np.sin(q[1])), abs=1e-12)


@pytest.mark.parametrize("method", ["smm", "cct", "ldmm"])
def test_batch_equals_per_state(method):
    arm = impmap.fum_scara()
    n = 500
    q = RNG.uniform(-np.pi, np.pi, (n, 2))
    qd = RNG.normal(size=(n, 2))
    f = RNG.normal(scale=20.0, size=(n, 2))
    gains = impmap.CartesianGains(*random_gains(2))
    batch = impmap.map_to_joint(method, arm, q, qd, f, gains)
    assert batch.mass.shape == (n, 2, 2)
    assert batch.stiffness.shape == (n, 2, 2)
    for i in range(n):
        one = impmap.map_to_joint(method, arm, q[i], qd[i], f[i], gains)
        for b, o in zip(batch, one):
            assert np.array_equal(b[i], o)
    # A single-state argument beside batched ones applies to every state.
    bcast = impmap.map_to_joint(method, arm, q, qd[0], None, gains)
    for i in (0, n // 2, n - 1):
        one = impmap.map_to_joint(method, arm, q[i], qd[0], None, gains)
        assert np.array_equal(bcast.damping[i], one.damping)
    # Non-contiguous and list inputs give the same numbers.
    strided = np.asfortranarray(q)
    assert np.array_equal(impmap.map_to_joint(method, arm, strided, qd, f, gains).mass, batch.mass)
    lst = impmap.map_to_joint(method, arm, list(q[3]), list(qd[3]), list(f[3]), gains)
    assert np.array_equal(lst.stiffness, batch.stiffness[3])


@pytest.mark.parametrize("method", ["smm", "cct", "ldmm"])
def test_map_to_cartesian_inverts_map_to_joint(method):
    arm = impmap.fum_scara()
    for _ in range(50):
        q = np.array([RNG.uniform(-np.pi, np.pi), RNG.uniform(0.3, 2.8)])
        qd = RNG.normal(size=2)
        f = RNG.normal(scale=20.0, size=2)
        mx, dx, kx = random_gains(2)
        joint = impmap.map_to_joint(method, arm, q, qd, f, impmap.CartesianGains(mx, dx, kx))
        cart = impmap.map_to_cartesian(method, arm, q, qd, f, joint)
        for got, want in ((cart.mass, mx), (cart.damping, dx), (cart.stiffness, kx)):
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.abs(want).max())
    # the batch form
    q = np.column_stack([RNG.uniform(-1, 1, 20), RNG.uniform(0.5, 2.5, 20)])
    mx, dx, kx = random_gains(2)
    joint = impmap.map_to_joint(method, arm, q, None, None, impmap.CartesianGains(mx, dx, kx))
    cart = impmap.map_to_cartesian(method, arm, q, None, None, joint)
    assert cart.mass.shape == (20, 2, 2)
    np.testing.assert_allclose(cart.stiffness, np.broadcast_to(kx, (20, 2, 2)), rtol=1e-9, atol=1e-8)


def test_singular_jacobian_raises_singularity_error():
    arm = impmap.fum_scara()
    g = impmap.CartesianGains([10, 10], [100, 100], [100, 100])
    q = np.array([0.0, 0.0])  # stretched along x: J's first row is exactly zero
    joint = impmap.map_to_joint("smm", arm, q, None, None, g)
    with pytest.raises(impmap.SingularityError, match="not invertible"):
        impmap.map_to_cartesian("smm", arm, q, None, None, joint)
    assert issubclass(impmap.SingularityError, RuntimeError)


UR5_Q = [0.3, -1.2, 1.5, -1.9, -1.5, 0.4]


def test_urdf_kinematics_agree_with_the_binary(root, run_bin):
    urdf = root / "robots" / "ur5" / "ur5.urdf"
    wrench = [1.0, -2.0, -20.0, 0.5, 1.0, -0.3]
    qd = [0.1, -0.2, 0.3, 0.05, -0.1, 0.2]
    p = run_bin(
        "kinematics", "--urdf", str(urdf), "--tip", "tool0",
        "--q", ",".join(map(str, UR5_Q)), "--qd", ",".join(map(str, qd)),
        "--wrench", ",".join(map(str, wrench)), "--json",
    )
    assert p.returncode == 0, p.stderr
    want = json.loads(p.stdout)
    robot = impmap.Robot.from_urdf(urdf, tip="tool0")
    assert robot.dof == 6 and robot.task_dim == 6
    k = robot.kinematics(np.array(UR5_Q), np.array(qd), np.array(wrench))
    flat = {key: np.array(want[key], dtype=float) for key in ("J", "J_dot", "K_g", "p", "R")}
    assert np.array_equal(k.j, flat["J"]), (k.j, flat["J"])
    assert np.array_equal(k.j_dot, flat["J_dot"])
    assert np.array_equal(k.k_g, flat["K_g"])
    assert np.array_equal(k.x, flat["p"])
    assert np.array_equal(k.rotation, flat["R"])
    assert k.singularity_measure == want["singularity_measure"]


def test_urdf_mapping_agrees_with_the_binary(root, run_bin):
    urdf = root / "robots" / "ur5" / "ur5.urdf"
    mass = [5, 5, 5, 0.5, 0.5, 0.5]
    damping = [50, 50, 50, 5, 5, 5]
    stiffness = [300, 300, 300, 30, 30, 30]
    wrench = [0, 0, -20, 0, 1, 0]
    args = [
        "map", "--urdf", str(urdf), "--tip", "tool0", "--q", ",".join(map(str, UR5_Q)),
        "--mass", ",".join(map(str, mass)), "--damping", ",".join(map(str, damping)),
        "--stiffness", ",".join(map(str, stiffness)),
        "--wrench", ",".join(map(str, wrench)), "--json",
    ]
    p = run_bin(*args)
    assert p.returncode == 0, p.stderr
    want = json.loads(p.stdout)["models"]
    robot = impmap.Robot.from_urdf(str(urdf), tip="tool0")
    gains = impmap.CartesianGains(mass, damping, stiffness)
    for method in ("smm", "cct", "ldmm"):
        got = impmap.map_to_joint(method, robot, np.array(UR5_Q), None, np.array(wrench, float), gains)
        w = want[method.upper()]
        assert np.array_equal(got.mass, np.array(w["mass"]))
        assert np.array_equal(got.damping, np.array(w["damping"]))
        assert np.array_equal(got.stiffness, np.array(w["stiffness"]))
        assert got.stiffness_kind == w["stiffness_kind"]


def test_urdf_position_task_and_dynamics(root):
    urdf = root / "robots" / "ur5" / "ur5.urdf"
    pos = impmap.Robot.from_urdf(urdf, tip="tool0", task="position")
    pose = impmap.Robot.from_urdf(urdf, tip="tool0")
    q = np.array(UR5_Q)
    kp, k6 = pos.kinematics(q), pose.kinematics(q)
    assert pos.task_dim == 3
    assert np.array_equal(kp.j, k6.j[:3])
    m = pose.mass_matrix(q)
    assert m.shape == (6, 6)
    np.testing.assert_allclose(m, m.T, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(m) > 0)
    nle = pose.nonlinear_effects(q, np.zeros(6))
    g0 = pose.nonlinear_effects(q, np.zeros(6), gravity=np.zeros(3))
    assert nle.shape == (6,) and np.abs(nle).max() > 1.0
    np.testing.assert_allclose(g0, 0.0, atol=1e-12)
    with pytest.raises(impmap.ImpmapValueError, match="rigid-body model"):
        impmap.fum_scara().mass_matrix(np.zeros(2))


def test_damping_from_ratio_diagonal_case():
    d = impmap.damping_from_ratio([25.0, 4.0], [50.0, 9.0], 0.7)
    np.testing.assert_allclose(d, np.diag([2 * 0.7 * np.sqrt(25 * 50), 2 * 0.7 * np.sqrt(4 * 9)]), rtol=1e-12)


def test_planar_mapping_agrees_with_the_binary_at_random_states(run_bin):
    """The Rust library's own numbers (``impmap map --json``, the canonical gains) at random
    states, bit for bit."""
    arm = impmap.fum_scara()
    gains = impmap.CartesianGains([10.0, 10.0], [100.0, 100.0], [100.0, 100.0])
    for _ in range(15):
        q = RNG.uniform(-np.pi, np.pi, 2)
        qd = RNG.normal(size=2)
        f = RNG.normal(scale=20.0, size=2)
        p = run_bin(
            "map", "--unit", "rad", "--json",
            f"--q1={float(q[0])!r}", f"--q2={float(q[1])!r}", f"--qd1={float(qd[0])!r}", f"--qd2={float(qd[1])!r}",
            f"--fx={float(f[0])!r}", f"--fy={float(f[1])!r}",
        )
        assert p.returncode == 0, p.stderr
        want = json.loads(p.stdout)
        assert np.array_equal(arm.kinematics(q).j, np.array(want["jacobian"]))
        for method in ("smm", "cct", "ldmm"):
            got = impmap.map_to_joint(method, arm, q, qd, f, gains)
            w = want["models"][method.upper()]
            for name in ("mass", "damping", "stiffness"):
                assert np.array_equal(getattr(got, name), np.array(w[name])), (method, name)


def test_urdf_batch_equals_per_state(root):
    robot = impmap.Robot.from_urdf(root / "robots" / "ur5" / "ur5.urdf", tip="tool0")
    gains = impmap.CartesianGains(*random_gains(6))
    q = RNG.uniform(-np.pi, np.pi, (40, 6))
    qd = RNG.normal(size=(40, 6))
    w = RNG.normal(scale=10.0, size=(40, 6))
    for method in ("smm", "cct", "ldmm"):
        batch = impmap.map_to_joint(method, robot, q, qd, w, gains)
        assert batch.stiffness.shape == ((40, 6, 6))
        for i in range(0, 40, 7):
            one = impmap.map_to_joint(method, robot, q[i], qd[i], w[i], gains)
            for b, o in zip(batch, one):
                assert np.array_equal(b[i], o)
