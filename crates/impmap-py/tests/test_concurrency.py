"""simulate() releases the GIL: another Python thread runs meanwhile. (The wall-time gain of
two simulations on two threads is a measurement, in benches/bench.py, not a test.)"""

import threading
import time

import impmap


def test_python_runs_while_simulate_runs():
    done = threading.Event()
    ticks = 0

    def sim():
        for _ in range(3):
            impmap.simulate()
        done.set()

    t = threading.Thread(target=sim)
    t.start()
    # Counts while the simulations run; with the GIL held the loop would not advance.
    while not done.is_set():
        ticks += 1
        time.sleep(0)
    t.join()
    assert ticks > 1000, ticks
