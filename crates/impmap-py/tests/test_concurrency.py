"""simulate() releases the GIL: another Python thread runs meanwhile, and on this 2-core
machine two simulations in two threads take less wall time than one after the other."""

import os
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


def sequential(runs: int) -> float:
    t0 = time.perf_counter()
    for _ in range(2 * runs):
        impmap.simulate()
    return time.perf_counter() - t0


def parallel(runs: int) -> float:
    def work():
        for _ in range(runs):
            impmap.simulate()

    threads = [threading.Thread(target=work) for _ in range(2)]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return time.perf_counter() - t0


def test_two_threads_are_faster_than_sequential():
    if (os.cpu_count() or 1) < 2:
        import pytest

        pytest.skip("needs two cores")
    impmap.simulate()  # warm up
    results = []
    # The machine may be shared with builds whose load comes and goes: each attempt measures in
    # the order sequential, parallel, parallel, sequential, so that a load that changes
    # steadily during the attempt weighs on both sides alike. With the GIL held the ratio would
    # be about 1; on two idle cores it is about 0.55. Up to five attempts, one clear win needed.
    for attempt in range(5):
        s1 = sequential(2)
        p1 = parallel(2)
        p2 = parallel(2)
        s2 = sequential(2)
        ratio = (p1 + p2) / (s1 + s2)
        results.append(round(ratio, 3))
        if ratio < 0.85:
            return
        time.sleep(0.5 * (attempt + 1))
    load = os.getloadavg()[0]
    message = (
        f"two threads were not faster than sequential (parallel/sequential per attempt: {results}; "
        f"load average {load:.2f} on {os.cpu_count()} cores)"
    )
    if load > (os.cpu_count() or 1) + 2.0:
        # Other processes keep every core busy (our two threads add at most 2 to the load): no
        # wall-clock speed-up can be measured. The GIL release itself is shown, independently
        # of the load, by test_python_runs_while_simulate_runs.
        import pytest

        pytest.skip("machine saturated by other processes; " + message)
    raise AssertionError(message)
