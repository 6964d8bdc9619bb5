#!/usr/bin/env python3
"""Soak: the release server under mixed load, loopback only, bounded in time.

For SOAK_SECS (default 60) seconds, 64 connections at once send valid small
and large requests together with the probes of the reliability tests (a
computation that never ends, stalled bodies, half-sent headers, a request
over the memory budget, a request refused before work, a client that never
reads its answer), while one more times GET /health every 10 ms.

It fails (exit 1) on any unexpected status, on a valid request that did not
get its 200, when /health's p99 is 10 ms or more, or when the resident
memory of the server and its workers does not come back to its start
(within 64 MiB) after the load.

Usage: scripts/soak.py BINARY   (prints a summary and a last line
"soak: N passed, M failed"; the server's log goes to SOAK_SERVER_LOG,
default target/soak-server.log)
"""

import http.client
import json
import os
import socket
import subprocess
import sys
import threading
import time

SECS = float(os.environ.get("SOAK_SECS", "60"))
PORT = int(os.environ.get("SOAK_PORT", "18097"))
HOST = "127.0.0.1"
SETTINGS = {
    "VIBRATION_DEADLINE_SECS": "3",
    "VIBRATION_BODY_TIMEOUT_SECS": "2",
    "VIBRATION_HEADER_TIMEOUT_SECS": "2",
    "VIBRATION_IDLE_TIMEOUT_SECS": "8",
    "VIBRATION_MEMORY_BUDGET_BYTES": str(96 << 20),
    "VIBRATION_MAX_ANSWER_BYTES": str(1 << 30),
    "VIBRATION_LOG": "warn",
}


def chain(n, dense):
    """A fixed-fixed chain of n unit masses and springs."""
    if dense:
        k = [[2.0 if i == j else -1.0 if abs(i - j) == 1 else 0.0 for j in range(n)] for i in range(n)]
        m = [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
        return {"mass": m, "stiffness": k}
    springs = [{"dofs": [0], "stiffness": 1}] + [{"dofs": [i - 1, i], "stiffness": 1} for i in range(1, n)]
    return {"masses": [1.0] * n, "springs": springs}


SDOF = {"mass": 1, "stiffness": 100, "damping": 0.5}
SMALL = [
    ("/v1/sdof/properties", {"system": SDOF}),
    ("/v1/modal", {"model": {"mass": [[2, 0], [0, 1]], "stiffness": [[6, -2], [-2, 4]]}}),
    ("/v1/sdof/free-response", {"system": SDOF, "initial": {"displacement": 1},
                                "time": {"start": 0, "end": 1, "samples": 200}}),
    ("/v1/mdof/sweep", {"model": chain(5, False), "force": {"amplitude": [1, 0, 0, 0, 0]},
                        "frequencies": {"unit": "hz", "start": 0.01, "end": 0.5, "points": 200}}),
]
LARGE = [
    ("/v1/modal", {"model": chain(200, True)}),
    ("/v1/sdof/free-response", {"system": SDOF, "initial": {"displacement": 1},
                                "time": {"start": 0, "end": 10, "samples": 100_000}}),
]
RUNAWAY = {"model": {"mass": [[1e-300]], "stiffness": [[-1]], "damping": [[-1]]},
           "initial": {"displacement": [1]}, "time": {"values": [1]}}
OVER_BUDGET = {"system": SDOF, "initial": {"displacement": 1},
               "time": {"start": 0, "end": 100, "samples": 1_000_000}}
N_HUGE = 200_000
HUGE_MODAL = {"model": chain(N_HUGE, False), "modes": N_HUGE}


class Tally:
    def __init__(self):
        self.lock = threading.Lock()
        self.counts = {}
        self.unexpected = []
        self.health_ms = []

    def add(self, kind, status, expected):
        with self.lock:
            key = (kind, status)
            self.counts[key] = self.counts.get(key, 0) + 1
            if status not in expected and len(self.unexpected) < 20:
                self.unexpected.append(f"{kind}: {status}, expected {sorted(expected)}")

    def bad(self):
        return sum(n for (k, s), n in self.counts.items() if s not in EXPECTED[k])


EXPECTED = {
    "small": {200}, "large": {200}, "runaway": {503}, "over-budget": {422},
    "huge-modal": {422}, "stalled-body": {408}, "half-headers": {"closed", 408},
    "slow-reader": {"closed"}, "health": {200},
}


def post(conn, path, body):
    conn.request("POST", path, body=body, headers={"Content-Type": "application/json"})
    res = conn.getresponse()
    res.read()
    return res.status


def poster(tally, kind, requests, until):
    """Posts `requests` round-robin on one keep-alive connection."""
    encoded = [(p, json.dumps(b).encode()) for p, b in requests]
    conn = http.client.HTTPConnection(HOST, PORT, timeout=30)
    i = 0
    while time.monotonic() < until:
        path, body = encoded[i % len(encoded)]
        i += 1
        try:
            status = post(conn, path, body)
        except (OSError, http.client.HTTPException) as e:
            status = f"error {type(e).__name__}"
            conn.close()
            conn = http.client.HTTPConnection(HOST, PORT, timeout=30)
        tally.add(kind, status, EXPECTED[kind])


def raw(tally, kind, payload, until, read_answer=True):
    """Sends `payload` on a fresh socket and waits for the server's word."""
    while time.monotonic() < until:
        s = socket.create_connection((HOST, PORT), timeout=30)
        try:
            s.sendall(payload)
            if not read_answer:
                time.sleep(12)  # never read: the server must give up on us
                status = "closed"
                try:
                    s.setblocking(False)
                    while s.recv(1 << 20):
                        pass
                except BlockingIOError:
                    status = "open"
                except OSError:
                    pass
            else:
                head = s.recv(12)
                status = int(head[9:12]) if head.startswith(b"HTTP/1.1 ") else "closed"
        except OSError:
            status = "closed"
        finally:
            s.close()
        tally.add(kind, status, EXPECTED[kind])


def health(tally, until):
    conn = http.client.HTTPConnection(HOST, PORT, timeout=30)
    while time.monotonic() < until:
        t = time.perf_counter()
        conn.request("GET", "/health")
        res = conn.getresponse()
        res.read()
        tally.health_ms.append((time.perf_counter() - t) * 1e3)
        tally.add("health", res.status, EXPECTED["health"])
        time.sleep(0.01)


def tree_rss(pid):
    """Resident bytes of `pid` and its children."""
    total = 0
    pids = [pid]
    try:
        pids += [int(p) for p in open(f"/proc/{pid}/task/{pid}/children").read().split()]
    except OSError:
        pass
    for p in pids:
        try:
            for line in open(f"/proc/{p}/status"):
                if line.startswith("VmRSS:"):
                    total += int(line.split()[1]) * 1024
        except OSError:
            pass
    return total


def main():
    binary = sys.argv[1]
    env = dict(os.environ, **SETTINGS, VIBRATION_BIND=f"{HOST}:{PORT}")
    # the server's own lines (a warning per replaced worker) go to a file
    log_path = os.environ.get("SOAK_SERVER_LOG", "target/soak-server.log")
    try:
        log = open(log_path, "w")
    except OSError:
        log = subprocess.DEVNULL
    server = subprocess.Popen([binary], env=env, stdout=log, stderr=log)
    try:
        for _ in range(200):
            try:
                socket.create_connection((HOST, PORT), timeout=1).close()
                break
            except OSError:
                time.sleep(0.05)
        tally = Tally()
        # warm up every path once, then take the baseline
        warm = http.client.HTTPConnection(HOST, PORT, timeout=30)
        for path, body in SMALL + LARGE:
            post(warm, path, json.dumps(body).encode())
        warm.close()
        time.sleep(0.5)
        rss_start = tree_rss(server.pid)
        peak = [rss_start]
        until = time.monotonic() + SECS
        stalled = (b"POST /v1/modal HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                   b"Content-Length: 100\r\n\r\n{")
        half = b"POST /v1/modal HTTP/1.1\r\nHost: x\r\nContent-Ty"
        big = json.dumps(LARGE[1][1]).encode()
        unread = (b"POST /v1/sdof/free-response HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                  + f"Content-Length: {len(big)}\r\n\r\n".encode() + big)
        threads = [threading.Thread(target=health, args=(tally, until))]
        threads += [threading.Thread(target=poster, args=(tally, "small", SMALL, until)) for _ in range(44)]
        threads += [threading.Thread(target=poster, args=(tally, "large", LARGE, until)) for _ in range(8)]
        threads += [threading.Thread(target=poster, args=(tally, "runaway", [("/v1/mdof/free-response", RUNAWAY)], until))]
        threads += [threading.Thread(target=poster, args=(tally, "over-budget", [("/v1/sdof/free-response", OVER_BUDGET)], until))]
        threads += [threading.Thread(target=poster, args=(tally, "huge-modal", [("/v1/modal", HUGE_MODAL)], until))]
        threads += [threading.Thread(target=raw, args=(tally, "stalled-body", stalled, until)) for _ in range(3)]
        threads += [threading.Thread(target=raw, args=(tally, "half-headers", half, until)) for _ in range(3)]
        threads += [threading.Thread(target=raw, args=(tally, "slow-reader", unread, until, False)) for _ in range(2)]

        def watch():
            while time.monotonic() < until:
                peak[0] = max(peak[0], tree_rss(server.pid))
                time.sleep(0.5)

        threads.append(threading.Thread(target=watch))
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        # memory back to its start once the load is gone
        rss_end = tree_rss(server.pid)
        for _ in range(40):
            if rss_end <= rss_start + (64 << 20):
                break
            time.sleep(0.25)
            rss_end = tree_rss(server.pid)
        ms = sorted(tally.health_ms)
        p = lambda q: ms[min(len(ms) - 1, int(q * (len(ms) - 1)))] if ms else float("nan")
        print(f"soak: {SECS:.0f} s, {len(threads) - 2} connections besides /health")
        for (kind, status), n in sorted(tally.counts.items(), key=str):
            print(f"  {kind:13} {status!s:10} {n}")
        print(f"  /health: {len(ms)} probes, p50 {p(0.5):.2f} ms, p99 {p(0.99):.2f} ms, max {p(1.0):.2f} ms")
        mib = lambda b: b / (1 << 20)
        print(f"  resident (server and workers): start {mib(rss_start):.0f} MiB, peak {mib(peak[0]):.0f} MiB, "
              f"end {mib(rss_end):.0f} MiB")
        failures = list(tally.unexpected)
        if p(0.99) >= 10.0:
            failures.append(f"/health p99 {p(0.99):.2f} ms")
        if rss_end > rss_start + (64 << 20):
            failures.append(f"resident memory {mib(rss_end):.0f} MiB after, {mib(rss_start):.0f} MiB before")
        if server.poll() is not None:
            failures.append(f"the server exited ({server.returncode})")
        for f in failures:
            print(f"  FAILED: {f}")
        checks = sum(tally.counts.values()) + 3
        failed = tally.bad() + (len(failures) - len(tally.unexpected))
        print(f"soak: {checks - failed} passed, {failed} failed")
        return 1 if failures or failed else 0
    finally:
        server.terminate()
        try:
            server.wait(timeout=40)
        except subprocess.TimeoutExpired:
            server.kill()


if __name__ == "__main__":
    sys.exit(main())
