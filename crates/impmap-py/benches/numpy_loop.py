"""The baseline: the paper's simulation as a researcher would write it in plain numpy.

Four models side by side — CIC in task space and the joint-space laws of SMM, CCT and LDMM —
on the FUM SCARA's planar part, driven by the canonical force (spec §5), integrated with ode3
(Bogacki–Shampine, three evaluations per step) at h = 0.1 ms, with the error of each joint
model against CIC tracked at every step. One numpy call per small operation, no vectorisation
across steps (each step depends on the previous one) — the straightforward loop.

`run(end_time)` returns the per-model maxima of |X − X_CIC| and the wall time; the benchmark
(bench.py) runs a shortened scenario and extrapolates to the paper's 20 s.
"""

import time

import numpy as np

L1, L2 = 0.4, 0.3
MX = np.diag([10.0, 10.0])
DX = np.diag([100.0, 100.0])
KX = np.diag([100.0, 100.0])
MX_INV = np.linalg.inv(MX)
Q0 = np.array([0.0, np.pi / 2])
# (start [s], duration [s], amplitude [N], direction)
SEGMENTS = [(0.0, 5.0, 20.0, np.array([0.0, -1.0])), (10.0, 5.0, 20.0, np.array([-1.0, 0.0]))]


def force(t):
    f = np.zeros(2)
    for t0, dur, amp, u in SEGMENTS:
        tau = t - t0
        if 0.0 <= tau <= dur:
            f += amp * np.sin(np.pi * tau / dur) ** 2 * u
    return f


def fk(q):
    return np.array([L1 * np.cos(q[0]) + L2 * np.cos(q[0] + q[1]), L1 * np.sin(q[0]) + L2 * np.sin(q[0] + q[1])])


def jacobians(q, qd):
    s1, c1 = np.sin(q[0]), np.cos(q[0])
    s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    j = np.array([[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12]])
    w1, w12 = qd[0], qd[0] + qd[1]
    jd = np.array(
        [[-L1 * c1 * w1 - L2 * c12 * w12, -L2 * c12 * w12], [-L1 * s1 * w1 - L2 * s12 * w12, -L2 * s12 * w12]]
    )
    return j, jd


def geometric_stiffness(q, f):
    a = -(f[0] * (L1 * np.cos(q[0]) + L2 * np.cos(q[0] + q[1])) + f[1] * (L1 * np.sin(q[0]) + L2 * np.sin(q[0] + q[1])))
    b = -(f[0] * L2 * np.cos(q[0] + q[1]) + f[1] * L2 * np.sin(q[0] + q[1]))
    return np.array([[a, b], [b, b]])


X0 = fk(Q0)


def cic_rhs(t, y):
    xe, xed = y[:2], y[2:]
    xedd = MX_INV @ (force(t) - DX @ xed - KX @ xe)
    return np.concatenate([xed, xedd])


def joint_rhs(method):
    def rhs(t, y):
        q, qd = y[:2], y[2:]
        f = force(t)
        j, jd = jacobians(q, qd)
        m = j.T @ MX @ j
        d = j.T @ DX @ j
        tau = j.T @ f
        if method == "smm":
            rhs_ = tau - d @ qd - j.T @ KX @ j @ (q - Q0)
        elif method == "cct":
            rhs_ = tau - d @ qd - (j.T @ KX @ j + geometric_stiffness(q, f)) @ (q - Q0)
        else:
            rhs_ = tau - (d + j.T @ MX @ jd) @ qd - j.T @ KX @ (fk(q) - X0)
        return np.concatenate([qd, np.linalg.solve(m, rhs_)])

    return rhs


def ode3_step(f, t, y, h):
    k1 = f(t, y)
    k2 = f(t + 0.5 * h, y + 0.5 * h * k1)
    k3 = f(t + 0.75 * h, y + 0.75 * h * k2)
    return y + h * (2.0 / 9.0 * k1 + 1.0 / 3.0 * k2 + 4.0 / 9.0 * k3)


def run(end_time=20.0, h=1e-4):
    steps = int(round(end_time / h))
    cic = np.zeros(4)
    models = {m: (joint_rhs(m), np.concatenate([Q0, np.zeros(2)])) for m in ("smm", "cct", "ldmm")}
    state = {m: y for m, (_, y) in models.items()}
    max_err = dict.fromkeys(state, 0.0)
    started = time.perf_counter()
    for k in range(steps):
        t = k * h
        cic = ode3_step(cic_rhs, t, cic, h)
        x_cic = X0 + cic[:2]
        for m, (rhs, _) in models.items():
            state[m] = ode3_step(rhs, t, state[m], h)
            max_err[m] = max(max_err[m], float(np.linalg.norm(fk(state[m][:2]) - x_cic)))
    return max_err, time.perf_counter() - started, steps


if __name__ == "__main__":
    import sys

    end = float(sys.argv[1]) if len(sys.argv) > 1 else 20.0
    err, wall, steps = run(end)
    print(f"{steps} steps of four models in {wall:.2f} s; max |X - X_CIC|: {err}")
