"""A 1 kHz admittance loop written in Python, driving impmap's Rust controller.

A simulated operator pushes the FUM SCARA's end-effector along -y for 2 s and lets go; the
controller (LDMM, the paper's Table 2 gains, a 20 Hz sensor filter, only the y axis kept) turns
the measured force into joint position commands, as the paper's experiment does. In a real
loop, `out.q_cmd` (with `qd_cmd`, `qdd_cmd` as feed-forward) goes to the joint controller.

Run: python examples/python/controller_loop.py
"""

import time

import numpy as np

import impmap

arm = impmap.fum_scara()
gains = impmap.CartesianGains(mass=[25.0, 25.0], damping=[125.0, 125.0], stiffness=[50.0, 50.0])
q0 = np.array([0.0, np.pi / 2])  # equilibrium [rad]
ctrl = impmap.Controller(arm, "ldmm", gains, q0, cutoff_hz=20.0, keep_axes=(False, True))

dt = 1e-3  # 1 kHz
rng = np.random.default_rng(1)
wrench = np.zeros(2)
peak_y, held, cycle_times = 0.0, 0, []
for k in range(4000):
    t = k * dt
    push = -10.0 * np.sin(np.pi * t / 2.0) ** 2 if t < 2.0 else 0.0  # [N]
    wrench[0] = 0.3 + rng.normal(scale=0.05)  # sensor x: bias and noise, dropped by keep_axes
    wrench[1] = push + rng.normal(scale=0.05)
    started = time.perf_counter()
    out = ctrl.update(wrench, dt)
    cycle_times.append(time.perf_counter() - started)
    held += out.held
    peak_y = min(peak_y, out.x_cmd[1] - 0.3)

x = out.x_cmd
print(f"1 kHz loop, {k + 1} cycles ({ctrl.time:.3f} s of control time)")
print(f"peak displacement along -y: {-peak_y * 1000:.2f} mm; final X = ({x[0]:.6f}, {x[1]:.6f}) m")
print(f"off-axis (x) deviation at the end: {abs(x[0] - 0.4):.2e} m; held cycles: {held}")
median, p99 = np.percentile(cycle_times, [50, 99]) * 1e6
print(f"update() from Python: median {median:.1f} us, 99th percentile {p99:.1f} us (budget 1000 us)")
