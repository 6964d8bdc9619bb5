"""What the Python benchmarks share: a median of timed runs, a free
loopback port, and the server they start on it."""

import contextlib
import gc
import socket
import subprocess
import time
import urllib.request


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


@contextlib.contextmanager
def serve(binary, *args):
    """The service `binary` (with `args`) on a free loopback port, up
    (its /health answers) for the block; yields the base URL."""
    port = free_port()
    server = subprocess.Popen([binary, "--bind", f"127.0.0.1:{port}", "--log", "warn", *args])
    base = f"http://127.0.0.1:{port}"
    try:
        for _ in range(100):
            try:
                urllib.request.urlopen(base + "/health")
                break
            except OSError:
                time.sleep(0.1)
        yield base
    finally:
        server.terminate()
        server.wait()
