"""ClosedLoop: the closed loop of ``impmap experiment`` stepped from Python.

Stepping equals running bit for bit, the run equals the CLI's ``timeseries.csv`` for the same
experiment, LDMM's command follows the CIC twin on an ideal plant (SMM's does not), and bad
inputs raise typed errors that name the field.
"""

import csv
import re

import numpy as np
import pytest

import impmap

HAND = {
    "direction": [0.0, -1.0],
    "stiffness": 300.0,
    "damping": 15.0,
    "lateral_stiffness": 40.0,
    "lateral_damping": 4.0,
    "start": 0.2,
    "reach_time": 1.0,
    "reach": 0.2,
    "hold_time": 1.0,
    "release_time": 0.5,
    "retract": 0.05,
}
GAINS = impmap.CartesianGains(mass=[25.0, 25.0], damping=[125.0, 125.0], stiffness=[50.0, 50.0])
Q0 = [0.0, np.pi / 2]


def loop(method="ldmm", **kw):
    args = dict(hand=HAND, sensor={"bias": [0.35, -0.6], "noise_std": [0.15, 0.15], "seed": 7})
    args.update(kw)
    return impmap.ClosedLoop(impmap.fum_scara(), method, GAINS, Q0, keep_axes=(False, True), **args)


def test_step_by_step_equals_run_bit_for_bit():
    a, b = loop(), loop()
    n = 1500
    run = a.run(n)
    steps = [b.step() for _ in range(n)]
    assert a.cycles == b.cycles == n
    for name in impmap.ClosedLoop.COLUMNS:
        stacked = np.concatenate([s[name] for s in steps])
        np.testing.assert_array_equal(run[name], stacked, err_msg=name)
    assert run["t"].shape == (n,) and run["q_cmd"].shape == (n, 2)
    assert run["t"][-1] == pytest.approx(n * 1e-3, abs=1e-12)
    # The push moved the arm along -y and the x force was dropped by the axis selection.
    assert run["x"][-1, 1] < 0.3 - 0.02
    assert np.all(run["force"][:, 0] == 0.0)
    assert np.any(run["force"][:, 1] < -5.0)


def test_ldmm_follows_the_cic_twin_on_an_ideal_plant_and_smm_does_not():
    def gap(method):
        r = loop(method, sensor=None).run(3000)
        np.testing.assert_array_equal(r["q"], r["q_cmd"])  # the ideal plant is the command
        travel = np.abs(r["x_twin"] - [0.4, 0.3]).max()
        return np.linalg.norm(r["x_cmd"] - r["x_twin"], axis=1).max(), travel

    ldmm, travel = gap("ldmm")
    smm, _ = gap("smm")
    assert travel > 0.05
    assert ldmm < 1e-9
    assert smm > 1e3 * ldmm and smm > 1e-6


def test_the_experiment_file_runs_as_the_cli_writes_it(root, tmp_path, run_bin):
    src = (root / "scenarios" / "paper-experiment.toml").read_text()
    src = re.sub(r"(?m)^end_time = .*$", "end_time = 2.0", src)
    src = re.sub(r"(?m)^methods = .*$", 'methods = ["cct", "ldmm"]', src)
    exp = tmp_path / "short.toml"
    exp.write_text(src)
    out = tmp_path / "out"
    r = run_bin("-q", "experiment", str(exp), "--out", str(out))
    assert r.returncode == 0, r.stderr
    with open(out / "timeseries.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    for method in ("cct", "ldmm"):
        cl = impmap.ClosedLoop.from_experiment(exp, method)
        first = cl.initial_sample()
        run = cl.run(2000)
        assert cl.failure is None
        samples = {k: np.concatenate([first[k], run[k]]) for k in first}
        stride = 10  # output_interval 0.01 s at a 1 ms control period
        assert len(rows) == 2000 // stride + 1
        cols = {
            "t": ("t",),
            "force_raw": (f"{method}_Fx_raw", f"{method}_Fy_raw"),
            "force": (f"{method}_Fx", f"{method}_Fy"),
            "q_cmd": (f"{method}_q1_cmd", f"{method}_q2_cmd"),
            "q": (f"{method}_q1", f"{method}_q2"),
            "x": (f"{method}_x", f"{method}_y"),
            "x_twin": (f"{method}_x_twin", f"{method}_y_twin"),
            "status": (f"{method}_status",),
        }
        for i, row in enumerate(rows):
            for key, names in cols.items():
                want = [float(row[n]) for n in names]
                got = np.atleast_1d(samples[key][i * stride])
                # ryu's shortest representation reads back to the same bits.
                np.testing.assert_array_equal(got, want, err_msg=f"{method} {key} row {i}")


def test_bad_inputs_name_the_field():
    with pytest.raises(impmap.ImpmapValueError, match="hand.reach_time"):
        loop(hand={**HAND, "reach_time": 0.0})
    with pytest.raises(impmap.ImpmapValueError, match="hand.direction"):
        loop(hand={**HAND, "direction": [0.0, -2.0]})
    with pytest.raises(impmap.ImpmapValueError, match="hand.stiffness"):
        loop(hand={k: v for k, v in HAND.items() if k != "stiffness"})
    with pytest.raises(impmap.ImpmapValueError, match="hand.speed"):
        loop(hand={**HAND, "speed": 1.0})
    with pytest.raises(impmap.ImpmapValueError, match="sensor.noise_std"):
        loop(sensor={"noise_std": [0.1, -0.1]})
    with pytest.raises(impmap.ImpmapValueError, match="control_period"):
        loop(control_period=0.0)
    with pytest.raises(impmap.ImpmapValueError, match="substeps"):
        loop(substeps=0)
    with pytest.raises(impmap.ShapeError, match="equilibrium"):
        impmap.ClosedLoop(impmap.fum_scara(), "ldmm", GAINS, [0.0, 1.0, 2.0], hand=HAND)
    with pytest.raises(impmap.ScenarioError, match="nope.toml"):
        impmap.ClosedLoop.from_experiment("nope.toml", "ldmm")
