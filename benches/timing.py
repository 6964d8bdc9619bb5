"""What the Python benchmarks share: a median of timed runs, and a free
loopback port for the server they start."""

import gc
import socket
import time


def median_ms(f, repeat=7):
    """The median of `repeat` timed calls of f [ms], after one untimed.
    Python's garbage collector is off while timing, as in `timeit`: a
    collection triggered by an earlier case's garbage would otherwise be
    billed to whichever call it lands in."""
    f()
    gc.collect()
    gc.disable()
    try:
        ts = []
        for _ in range(repeat):
            t = time.perf_counter()
            f()
            ts.append((time.perf_counter() - t) * 1e3)
    finally:
        gc.enable()
    return sorted(ts)[len(ts) // 2]


def free_port():
    """A loopback port free at the time of the call."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
