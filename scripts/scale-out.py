"""Horizontal scale-out on one machine: two replicas behind HAProxy.

usage: python3 scripts/scale-out.py [BINARY] [--seconds S] [--require-ratio R]

Each replica is the release binary pinned to one core with taskset (one
worker, standing in for a one-CPU node), with --drain-secs 1 (--drain-secs
changes it). HAProxy
(Debian's) balances them by least connections and probes /ready every
200 ms. wrk sends compute-heavy requests through it: the 10 lowest modes of
a 400-DOF chain without shapes, about 20 ms of LAPACK each, with a 2.7 kB
answer, so the load generator's and the balancer's own CPU is small beside
them. Three phases:
  1. the frontend with one replica behind it, then the one with both,
     alternately for three rounds: requests per second, and the median
     round's ratio;
  2. a rolling restart under load through the frontend with both. Each
     replica in turn gets SIGTERM, drains through /ready, exits, is started
     again and waits until HAProxy sees it up. Every request must succeed.
     HAProxy's own retries and redispatches are reported beside it, so the
     figure shows whether the drain alone kept clients whole.
Loopback only. Every process is killed at the end, and the whole run is
bounded (7 phases of about S s, plus 60 s). It prints the figures, then "scale-out: N
passed, 0 failed". A failed request is always a failure. A ratio below R
fails only with --require-ratio (CI runs it shortened and reports the
ratio).
"""

import argparse
import json
import math
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOFS = 400
ROUNDS = 3
passed = 0


def ok(what):
    global passed
    passed += 1
    print(f"ok: {what}")


def fail(what):
    print(f"FAIL: {what}")
    print(f"scale-out: {passed} passed, 1 failed")
    sys.exit(1)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def request_body():
    """The 10 lowest modes of a 400-DOF fixed-free chain, no shapes."""
    springs = [{"dofs": [0], "stiffness": 1.0}]
    springs += [{"dofs": [i, i + 1], "stiffness": 1.0 + 0.01 * i} for i in range(DOFS - 1)]
    return {"model": {"masses": [1.0] * DOFS, "springs": springs}, "modes": 10,
            "shapes": False}


def lowest_frequency(body):
    """The lowest ω of the chain, from its dense K (a check of the answer)."""
    import numpy as np
    k = np.zeros((DOFS, DOFS))
    for s in body["model"]["springs"]:
        d = s["dofs"]
        if len(d) == 1:
            k[d[0], d[0]] += s["stiffness"]
        else:
            i, j = d
            k[i, i] += s["stiffness"]
            k[j, j] += s["stiffness"]
            k[i, j] -= s["stiffness"]
            k[j, i] -= s["stiffness"]
    return math.sqrt(np.linalg.eigvalsh(k)[0])


class Replica:
    def __init__(self, binary, core, log, drain):
        self.binary, self.core, self.log, self.drain = binary, core, log, drain
        self.port = free_port()
        self.proc = None

    def start(self):
        self.proc = subprocess.Popen(
            ["taskset", "-c", str(self.core), self.binary, "--bind",
             f"127.0.0.1:{self.port}", "--workers", "1", "--drain-secs", str(self.drain),
             "--log", "warn"],
            stdout=subprocess.DEVNULL, stderr=self.log)
        deadline = time.time() + 20
        while not ready(self.port):
            if self.proc.poll() is not None or time.time() > deadline:
                fail(f"replica on core {self.core} did not start")
            time.sleep(0.05)

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        rc = self.proc.wait(timeout=40)
        if rc != 0:
            fail(f"replica on core {self.core} exited {rc} after SIGTERM")

    def kill(self):
        if self.proc and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


def ready(port):
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/ready", timeout=2) as r:
            return r.status == 200
    except (urllib.error.URLError, OSError):
        return False


HAPROXY = """\
global
    maxconn 1000
    tune.bufsize 65536
    stats socket {sock} mode 600 level admin
defaults
    mode http
    timeout connect 2s
    timeout client 60s
    timeout server 60s
    option http-keep-alive
    retries 3
    option redispatch
    # the computations are pure functions, so a POST may be sent again
    retry-on conn-failure empty-response
frontend one
    bind 127.0.0.1:{one}
    default_backend one
frontend two
    bind 127.0.0.1:{two}
    default_backend two
backend one
    balance leastconn
    option httpchk GET /ready
    http-check expect status 200
    default-server inter 200ms fall 1 rise 2
    server a 127.0.0.1:{a} check
backend two
    balance leastconn
    option httpchk GET /ready
    http-check expect status 200
    default-server inter 200ms fall 1 rise 2
    server a 127.0.0.1:{a} check
    server b 127.0.0.1:{b} check
"""


def haproxy_stats(sock):
    with socket.socket(socket.AF_UNIX) as s:
        s.connect(sock)
        s.sendall(b"show stat\n")
        data = b""
        while chunk := s.recv(65536):
            data += chunk
    lines = data.decode().splitlines()
    header = lines[0].lstrip("# ").split(",")
    return [dict(zip(header, l.split(","))) for l in lines[1:] if l]


def server_up(sock, backend, server):
    return any(r["pxname"] == backend and r["svname"] == server and r["status"] == "UP"
               for r in haproxy_stats(sock))


def wrk_command(port, seconds, connections, script):
    return ["wrk", "-t2", f"-c{connections}", f"-d{seconds}s", "--timeout", "30s",
            "-s", script, f"http://127.0.0.1:{port}/v1/modal"]


def wrk(port, seconds, connections, script):
    """Runs wrk; returns (requests/s, requests, failures, its output)."""
    out = subprocess.run(wrk_command(port, seconds, connections, script),
                         capture_output=True, text=True, timeout=seconds + 60).stdout
    return wrk_figures(out)


def wrk_figures(out):
    """(requests/s, requests, failures: non-2xx and socket errors, out)."""
    rate = float(re.search(r"Requests/sec:\s+([0-9.]+)", out).group(1))
    total = int(re.search(r"(\d+) requests in", out).group(1))
    non2xx = re.search(r"Non-2xx or 3xx responses: (\d+)", out)
    socket_errors = re.search(r"Socket errors: connect (\d+), read (\d+), write (\d+), "
                              r"timeout (\d+)", out)
    failures = (int(non2xx.group(1)) if non2xx else 0) + (
        sum(int(g) for g in socket_errors.groups()) if socket_errors else 0)
    return rate, total, failures, out


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("binary", nargs="?", default=str(ROOT / "target/release/vibration-service"))
    parser.add_argument("--seconds", type=float, default=10)
    parser.add_argument("--require-ratio", type=float, default=None)
    parser.add_argument("--drain-secs", type=float, default=1,
                        help="each replica's --drain-secs (0 shows what the drain is for)")
    args = parser.parse_args()
    if os.cpu_count() < 2:
        fail("needs two cores")
    seconds = max(2, int(args.seconds))
    body = request_body()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        log = open(tmp / "replicas.log", "w")
        replicas = [Replica(args.binary, core, log, args.drain_secs) for core in (0, 1)]
        haproxy = None
        try:
            for r in replicas:
                r.start()
            # the answer is right before it is timed
            req = urllib.request.Request(
                f"http://127.0.0.1:{replicas[0].port}/v1/modal",
                data=json.dumps(body).encode(), headers={"content-type": "application/json"})
            with urllib.request.urlopen(req, timeout=30) as resp:
                answer = json.load(resp)
            got = answer["modes"][0]["natural_frequency"]["rad_s"]
            want = lowest_frequency(body)
            if abs(got - want) > 1e-9 * want:
                fail(f"the request's lowest ω {got} is not numpy's {want}")
            ok(f"the timed request is right: lowest ω {got:.9f} rad/s (numpy {want:.9f})")

            sock = str(tmp / "haproxy.sock")
            one, two = free_port(), free_port()
            (tmp / "haproxy.cfg").write_text(HAPROXY.format(
                sock=sock, one=one, two=two, a=replicas[0].port, b=replicas[1].port))
            haproxy = subprocess.Popen(["haproxy", "-f", str(tmp / "haproxy.cfg")],
                                       stdout=subprocess.DEVNULL, stderr=log)
            deadline = time.time() + 10
            while not (os.path.exists(sock) and server_up(sock, "two", "a")
                       and server_up(sock, "two", "b")):
                if haproxy.poll() is not None or time.time() > deadline:
                    fail(f"HAProxy did not see both replicas up: {(tmp / 'replicas.log').read_text()}")
                time.sleep(0.1)
            script = tmp / "post.lua"
            (tmp / "body.json").write_text(json.dumps(body))
            script.write_text(
                'local f = io.open("%s") wrk.method = "POST" wrk.body = f:read("*a") f:close()\n'
                'wrk.headers["Content-Type"] = "application/json"\n' % (tmp / "body.json"))

            wrk(two, 1, 4, str(script))  # warm-up: every worker has run it
            # alternating rounds, so that a slow spell of the machine
            # falls on both sides; the ratio is the median round's
            ratios, failures = [], 0
            for round_ in range(ROUNDS):
                r1, n1, f1, _ = wrk(one, seconds, 8, str(script))
                r2, n2, f2, _ = wrk(two, seconds, 8, str(script))
                ratios.append(r2 / r1)
                failures += f1 + f2
                print(f"round {round_ + 1}: one replica {r1:.1f} requests/s ({n1}), "
                      f"two replicas {r2:.1f} requests/s ({n2}): {r2 / r1:.2f}x")
            ratio = sorted(ratios)[ROUNDS // 2]
            print(f"throughput ratio: {ratio:.2f}x (median of {ROUNDS} rounds; "
                  f"{min(ratios):.2f}-{max(ratios):.2f})")
            if failures:
                fail(f"{failures} requests failed under plain load")
            if args.require_ratio is not None and ratio < args.require_ratio:
                fail(f"ratio {ratio:.2f} below {args.require_ratio}")
            ok(f"two replicas serve {ratio:.2f}x the requests of one")

            # the rolling restart, under load
            before = {(s["pxname"], s["svname"]): s for s in haproxy_stats(sock)}
            roll_seconds = max(seconds, 8)
            load = subprocess.Popen(wrk_command(two, roll_seconds + 6, 8, str(script)),
                                    stdout=subprocess.PIPE, text=True)
            time.sleep(1)
            restarts = []
            for r, name in zip(replicas, ("a", "b")):
                t = time.time()
                r.stop()
                r.start()
                deadline = time.time() + 10
                while not server_up(sock, "two", name):
                    if time.time() > deadline:
                        fail(f"HAProxy did not see replica {name} up again")
                    time.sleep(0.05)
                restarts.append(time.time() - t)
                time.sleep(1)
            rate, total, failed, out = wrk_figures(load.communicate(timeout=roll_seconds + 70)[0])
            after = {(s["pxname"], s["svname"]): s for s in haproxy_stats(sock)}
            retries = sum(int(after[k].get("wretr") or 0) - int(before[k].get("wretr") or 0)
                          for k in after if k[0] == "two" and k[1] in ("a", "b"))
            redispatched = sum(int(after[k].get("wredis") or 0) - int(before[k].get("wredis") or 0)
                               for k in after if k[0] == "two" and k[1] in ("a", "b"))
            print(f"rolling restart: {total} requests at {rate:.1f}/s, {failed} failed; "
                  f"each replica stopped, drained, restarted and back up in "
                  f"{', '.join(f'{t:.1f}' for t in restarts)} s; "
                  f"HAProxy retried {retries} and redispatched {redispatched}")
            if failed:
                fail(f"{failed} requests failed during the rolling restart:\n{out}")
            ok("no request failed during the rolling restart of both replicas")
        finally:
            if haproxy and haproxy.poll() is None:
                haproxy.kill()
                haproxy.wait()
            for r in replicas:
                r.kill()
    print(f"scale-out: {passed} passed, 0 failed")


if __name__ == "__main__":
    main()
