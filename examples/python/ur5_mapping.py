"""The UR5 (robots/ur5/ur5.urdf) at one state: impmap's kinematics and its three mappings,
and, when Pinocchio is installed (pip install pin), Pinocchio's Jacobian beside impmap's.

Run: python examples/python/ur5_mapping.py
"""

import pathlib

import numpy as np

import impmap

URDF = pathlib.Path(__file__).resolve().parents[2] / "robots" / "ur5" / "ur5.urdf"
np.set_printoptions(precision=4, suppress=True, linewidth=120)

robot = impmap.Robot.from_urdf(URDF, tip="tool0")  # 6-D pose task
q = np.array([0.3, -1.2, 1.5, -1.9, -1.5, 0.4])  # [rad]
qd = np.array([0.2, -0.1, 0.3, 0.0, 0.1, -0.2])  # [rad/s]
wrench = np.array([0.0, 0.0, -20.0, 0.0, 1.0, 0.0])  # [N, N m], base axes, at the tip
k = robot.kinematics(q, qd, wrench)
print(f"UR5 {robot.joint_names}")
print("tip position p [m]:", k.x)
print("singularity measure:", round(k.singularity_measure, 4))
print("J (6x6, LOCAL_WORLD_ALIGNED, linear rows first):\n", k.j)

gains = impmap.CartesianGains(
    mass=[5.0, 5.0, 5.0, 0.5, 0.5, 0.5],  # kg, kg m^2
    damping=[50.0, 50.0, 50.0, 5.0, 5.0, 5.0],  # N s/m, N m s/rad
    stiffness=[300.0, 300.0, 300.0, 30.0, 30.0, 30.0],  # N/m, N m/rad
)
for method in ("smm", "cct", "ldmm"):
    imp = impmap.map_to_joint(method, robot, q, qd, wrench, gains)
    print(f"{method.upper()}: K diagonal {np.diag(imp.stiffness)} ({imp.stiffness_kind})")

try:
    import pinocchio as pin
except ImportError:
    print("Pinocchio is not installed (pip install pin): no comparison.")
    raise SystemExit(0)

model = pin.buildModelFromUrdf(str(URDF))
data = model.createData()
frame = model.getFrameId("tool0")
pin.forwardKinematics(model, data, q)
pin.updateFramePlacements(model, data)
j_pin = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
print("Pinocchio J:\n", j_pin)
print(f"max |J_impmap - J_pinocchio| = {np.abs(k.j - j_pin).max():.3e}")
print(f"max |p_impmap - p_pinocchio| = {np.abs(k.x - data.oMf[frame].translation).max():.3e}")
