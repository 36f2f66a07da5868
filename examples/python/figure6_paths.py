"""The paper's figure 6: end-effector paths of CIC, SMM, CCT and LDMM under the canonical
force, drawn with matplotlib from impmap.simulate().

Run: python examples/python/figure6_paths.py [--out paths.png]
"""

import argparse

import impmap

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="figure6_paths.png", help="output image (PNG, SVG, PDF)")
args = parser.parse_args()

result = impmap.simulate()  # the canonical scenario: 20 s, ode3, h = 0.1 ms, four models
summary = result.summary["models"]

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed (pip install matplotlib); the paths' error maxima are:")
    for label, m in summary.items():
        print(f"  {label}: max |X - X_CIC| = {m['max_error_norm']:.3e} m")
    raise SystemExit(0)

fig, ax = plt.subplots(figsize=(6, 5))
ax.plot(result.cic_x[:, 0], result.cic_x[:, 1], "k-", lw=2.5, label="CIC (reference)")
styles = {"SMM": ("tab:blue", "-"), "CCT": ("tab:orange", "-"), "LDMM": ("tab:green", "--")}
for label, m in result.models.items():
    color, ls = styles[label]
    err = summary[label]["max_error_norm"]
    ax.plot(m.x[:, 0], m.x[:, 1], color=color, ls=ls, lw=1.5, label=f"{label} (max error {err:.1e} m)")
ax.plot([0.4], [0.3], "ko", ms=4)
ax.set_xlabel("x [m]")
ax.set_ylabel("y [m]")
ax.set_title("End-effector paths (paper fig. 6)")
ax.set_aspect("equal", adjustable="datalim")
ax.grid(True, alpha=0.3)
ax.legend(loc="best", fontsize=8)
fig.tight_layout()
fig.savefig(args.out, dpi=150)
print(f"wrote {args.out}")
