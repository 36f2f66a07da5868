"""The Rust controller driven from a Python loop: LDMM (and CIC) follow the closed-form
response of M ÿ + D ẏ + K y = F; SMM drifts off the push axis; bad data holds the command."""

import numpy as np
import pytest

import impmap

M, D, K = 25.0, 125.0, 50.0  # Table 2 of the paper
Q0 = np.array([0.0, np.pi / 2])


def step_response(t, f):
    """y(t) of m ÿ + d ẏ + k y = f from rest (overdamped here)."""
    r1, r2 = np.roots([M, D, K])
    return f / K * (1.0 + (r2 * np.exp(r1 * t) - r1 * np.exp(r2 * t)) / (r1 - r2))


def gains():
    return impmap.CartesianGains([M, M], [D, D], [K, K])


@pytest.mark.parametrize("method", ["ldmm", "cic"])
def test_exact_methods_follow_the_cartesian_law(method):
    c = impmap.Controller(impmap.fum_scara(), method, gains(), Q0)
    x0 = c.equilibrium_task
    assert np.allclose(x0, [0.4, 0.3])
    dt, f = 1e-3, -10.0
    worst = 0.0
    for i in range(1, 2001):
        out = c.update(np.array([0.0, f]), dt)
        assert out.flags == [] and not out.held
        y = out.x_cmd[1] - x0[1]
        worst = max(worst, abs(y - step_response(i * dt, f)))
        assert abs(out.x_cmd[0] - x0[0]) < 1e-9
    assert worst < 1e-8, worst
    assert c.time == pytest.approx(2.0, abs=1e-12)
    # the command is consistent: X(q_cmd) == x_cmd
    k = impmap.fum_scara().kinematics(out.q_cmd)
    np.testing.assert_allclose(k.x, out.x_cmd, atol=1e-12)


def test_smm_leaves_the_push_axis():
    c = impmap.Controller(impmap.fum_scara(), "smm", gains(), Q0)
    for _ in range(3000):
        out = c.update(np.array([0.0, -40.0]), 1e-3)
    assert abs(out.x_cmd[0] - 0.4) > 1e-3


def test_bad_data_holds_and_recovers():
    c = impmap.Controller(impmap.fum_scara(), "ldmm", gains(), Q0, cutoff_hz=20.0, keep_axes=(False, True))
    for _ in range(100):
        good = c.update([0.3, -10.0], 1e-3)
    held = c.update(np.array([np.nan, -10.0]), 1e-3)
    assert held.held and "held_wrench_non_finite" in held.flags
    assert np.array_equal(held.q_cmd, good.q_cmd)
    assert np.all(held.qd_cmd == 0.0)
    bad_dt = c.update(np.array([0.3, -10.0]), -1.0)
    assert "held_dt_invalid" in bad_dt.flags
    again = c.update(np.array([0.3, -10.0]), 1e-3)
    assert not again.held
    assert abs(again.x_cmd[0] - 0.4) < 1e-9  # x was dropped by axis selection
    assert again.status == 0 and impmap.Controller.STATUS_FLAGS[0] == "held_wrench_non_finite"
    m = c.update(np.array([0.3, -10.0]), 1e-3, q_measured=again.q_cmd)
    assert np.allclose(m.tracking_error, 0.0)
    c.reset()
    assert c.time == 0.0
    assert np.array_equal(c.rest_output().q_cmd, Q0)


def test_set_gains_blends():
    c = impmap.Controller(impmap.fum_scara(), "ldmm", gains(), Q0, gain_time_constant=0.05)
    c.set_gains(impmap.CartesianGains([M, M], [D, D], [2 * K, 2 * K]))
    out = c.update(np.array([0.0, -10.0]), 1e-3)
    assert "blending_gains" in out.flags


def test_controller_loop_example_runs(root):
    import subprocess
    import sys

    p = subprocess.run(
        [sys.executable, str(root / "examples" / "python" / "controller_loop.py")],
        capture_output=True, text=True, check=False,
    )
    assert p.returncode == 0, p.stderr
    assert "1 kHz" in p.stdout
