"""Benchmarks of the Python package (a script, not timed tests); the medians go into
BENCHMARKS.md ("Python package").

    target/py-venv/bin/python crates/impmap-py/benches/bench.py [--numpy-seconds 1.0]

1. map_to_joint, one state of the planar 2R arm, per call from Python (target <= 2 us);
2. map_to_joint, one call on 1e6 states, per method (target >= 10 M states/s on one core:
   the batch runs on the calling thread);
3. simulate() of the canonical scenario (20 s, ode3, h = 0.1 ms, CIC + SMM + CCT + LDMM,
   200,000 steps) against the plain numpy loop of numpy_loop.py, which is run on the first
   `--numpy-seconds` of the scenario and extrapolated linearly to the 200,000 steps (its cost
   per step does not depend on the state); its error maxima are checked against impmap's
   for the same shortened run;
4. two simulate() calls on two Python threads against the same two one after the other
   (simulate() releases the GIL; on two idle cores the ratio is about 0.55, with the GIL held
   it would be about 1), measured alternately.
"""

import argparse
import os
import statistics
import sys
import timeit
import tomllib

import numpy as np

import impmap

sys.path.insert(0, os.path.dirname(__file__))
import numpy_loop  # noqa: E402

parser = argparse.ArgumentParser()
parser.add_argument("--numpy-seconds", type=float, default=1.0, help="simulated seconds of the numpy loop")
parser.add_argument("--repeat", type=int, default=7)
args = parser.parse_args()

arm = impmap.fum_scara()
gains = impmap.CartesianGains([10.0, 10.0], [100.0, 100.0], [100.0, 100.0])
q = np.array([0.1, 1.2])
qd = np.array([0.3, -0.1])
f = np.array([1.0, -20.0])

print(f"impmap {impmap.__version__}, numpy {np.__version__}, Python {sys.version.split()[0]}, "
      f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
print("\n1. map_to_joint, one state (planar 2R), per call:")
for method in ("smm", "cct", "ldmm"):
    n = 200_000
    times = timeit.repeat(lambda: impmap.map_to_joint(method, arm, q, qd, f, gains), number=n, repeat=args.repeat)
    print(f"   {method:5s} median {statistics.median(times) / n * 1e6:.3f} us  (min {min(times) / n * 1e6:.3f})")
n = 200_000
times = timeit.repeat(lambda: arm.kinematics(q, qd, f), number=n, repeat=args.repeat)
print(f"   kinematics median {statistics.median(times) / n * 1e6:.3f} us")

ctrl = impmap.Controller(arm, "ldmm", impmap.CartesianGains([25.0, 25.0], [125.0, 125.0], [50.0, 50.0]), np.array([0.0, np.pi / 2]))
w = np.array([0.0, -10.0])
times = timeit.repeat(lambda: ctrl.update(w, 1e-3), number=n, repeat=args.repeat)
print(f"   Controller.update (ldmm) median {statistics.median(times) / n * 1e6:.3f} us")

print("\n2. map_to_joint, batch of 1e6 states (planar 2R), one call:")
rng = np.random.default_rng(0)
Q = rng.uniform(-np.pi, np.pi, (1_000_000, 2))
QD = rng.normal(size=(1_000_000, 2))
F = rng.normal(scale=20.0, size=(1_000_000, 2))
for method in ("smm", "cct", "ldmm"):
    impmap.map_to_joint(method, arm, Q, QD, F, gains)  # first touch of the output memory
    times = timeit.repeat(lambda: impmap.map_to_joint(method, arm, Q, QD, F, gains), number=1, repeat=args.repeat)
    med = statistics.median(times)
    print(f"   {method:5s} median {med * 1e3:.1f} ms = {1e6 / med / 1e6:.1f} M states/s")

print("\n3. simulate(), canonical scenario (200,000 steps of four models):")
impmap.simulate()
times, integ = [], []
for _ in range(args.repeat):
    t = timeit.default_timer()
    r = impmap.simulate()
    times.append(timeit.default_timer() - t)
    integ.append(r.summary["timing"]["integration_seconds"])
sim_med = statistics.median(times)
print(f"   impmap.simulate() median {sim_med * 1e3:.1f} ms (integration alone {statistics.median(integ) * 1e3:.1f} ms)")

secs = args.numpy_seconds
err, wall, steps = numpy_loop.run(secs)
full = wall * 200_000 / steps
print(f"   numpy loop: {steps} steps in {wall:.2f} s -> {full:.1f} s extrapolated to 200,000 steps "
      f"({full / sim_med:.0f}x impmap.simulate())")
d = tomllib.loads(impmap.canonical_scenario())
d["simulation"]["end_time"] = secs
d["simulation"]["output_interval"] = min(secs, d["simulation"]["output_interval"])
d["force"]["segments"] = [s for s in d["force"]["segments"] if s["start"] < secs]
short = impmap.simulate(d).summary["models"]
for m, e in err.items():
    ref = short[m.upper()]["max_error_norm"]
    tol = 1e-12 + 1e-6 * ref  # round-off of X (~1e-16 m) over different operation orders
    status = "agrees" if abs(e - ref) <= tol else "DIFFERS"
    print(f"   check {m}: numpy max error {e:.6e} m, impmap {ref:.6e} m: {status}")

print("\n4. two simulate() calls on two threads against one after the other:")
import threading  # noqa: E402
import time  # noqa: E402


def _sequential():
    t0 = time.perf_counter()
    impmap.simulate()
    impmap.simulate()
    return time.perf_counter() - t0


def _parallel():
    threads = [threading.Thread(target=impmap.simulate) for _ in range(2)]
    t0 = time.perf_counter()
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    return time.perf_counter() - t0


ratios = []
for _ in range(args.repeat):
    s1, p1, p2, s2 = _sequential(), _parallel(), _parallel(), _sequential()
    ratios.append((p1 + p2) / (s1 + s2))
print(f"   parallel / sequential: median {statistics.median(ratios):.3f} over {len(ratios)} alternated pairs "
      f"(load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores)")
