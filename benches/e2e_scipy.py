"""End to end from Python against scipy in-process, on the four cases of
issue 19, in one run: the service through the Python client
(clients/python) with Arrow answers and with JSON answers, and scipy doing
the same computation in this process. Prints one line per case with the
medians and the ratios service / scipy.

Usage (a virtualenv with numpy, scipy, pyarrow and ./clients/python):
    python benches/e2e_scipy.py target/release/vibration-service [repeats]

The server is started here on a free loopback port with its defaults and
stopped at the end; the models are those of benches/scipy_baseline.py.
"""

import http.client
import json
import sys
import time

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from scipy_baseline import chain
from vibration_client import Client

import timing

BIN = sys.argv[1]
REPEAT = int(sys.argv[2]) if len(sys.argv) > 2 else 7



def median_ms(f, repeat=REPEAT):
    return timing.median_ms(f, repeat)


def masses(n):
    return [1.0 + (i % 7) / 7.0 for i in range(n)]


def springs(n, dashpot_on_first=0.0):
    """The chain of scipy_baseline.chain as springs (and one dashpot)."""
    out = [{"dofs": [0], "stiffness": 2.0}]
    if dashpot_on_first:
        out[0]["damping"] = dashpot_on_first
    out += [{"dofs": [i, i + 1], "stiffness": 1.0 + (i % 3)} for i in range(n - 1)]
    out.append({"dofs": [n - 1], "stiffness": 1.5})
    return out


def spring_table(n):
    """The springs of `springs(n)` as a table of numpy columns (NaN for
    the ground), the form for large models: the client sends its columns
    (and the masses) as an Arrow body."""
    i = np.concatenate([[0], np.arange(n - 1), [n - 1]])
    j = np.concatenate([[np.nan], np.arange(1, n), [np.nan]])
    k = np.concatenate([[2.0], 1.0 + np.arange(n - 1) % 3, [1.5]])
    return {"i": i, "j": j, "stiffness": k}


def dense(n, dashpot_on_first=0.0):
    """M, K, C of the chain, dense."""
    return chain(n, dashpot_on_first)


def sparse_chain(n):
    main = np.zeros(n)
    off = np.array([1.0 + (i % 3) for i in range(n - 1)])
    main[0] += 2.0
    main[:-1] += off
    main[1:] += off
    main[-1] += 1.5
    k = sp.diags([main, -off, -off], [0, -1, 1], format="csc")
    return sp.diags(masses(n), format="csc"), k


def cases():
    """(name, service call(client), scipy call)."""
    return [modal_case(), sparse_case(), sweep_case(), free_case()]


def modal_case():
    n = 1000
    model = {"masses": masses(n), "springs": springs(n)}
    m, k, _ = dense(n)
    return (
        "modal, 1000-DOF chain, all modes and shapes",
        lambda c: c.modal(model=model),
        lambda: sla.eigh(k, m),
    )


def sparse_case():
    n = 100_000
    big = {"masses": np.asarray(masses(n)), "springs": spring_table(n)}
    ms, ks = sparse_chain(n)
    return (
        "10 lowest modes of a 1e5-DOF chain",
        lambda c: c.modal(model=big, modes=10),
        lambda: spla.eigsh(ks, 10, ms, sigma=0),
    )


def sweep_case():
    n = 200
    omegas = 0.01 + np.arange(1000) * 0.003
    mm, kk, _ = dense(n)
    cc = 0.01 * mm + 0.01 * kk
    f = np.zeros(n)
    f[0] = 1.0
    sweep = {
        "model": {"masses": masses(n), "springs": springs(n),
                  "rayleigh": {"alpha": 0.01, "beta": 0.01}},
        "force": {"amplitude": f.tolist()},
        "frequencies": {"unit": "rad_s", "start": 0.01, "end": float(omegas[-1]), "points": 1000},
    }

    def modal_superposition():
        lam, phi = sla.eigh(kk, mm)
        d = np.diag(phi.T @ cc @ phi)
        g = phi.T @ f
        den = lam[None, :] - omegas[:, None] ** 2 + 1j * omegas[:, None] * d[None, :]
        x = (g[None, :] / den) @ phi.T
        return np.abs(x), np.angle(x)

    # scipy's side computes the curves alone: so does the service here
    # (`extrema: false`; the search over 200 outputs finds 46 000 extrema)
    return (
        "sweep, 200 DOFs x 1000 frequencies, Rayleigh (curves)",
        lambda c: c.mdof_sweep(**sweep, extrema=False),
        modal_superposition,
    )


def free_case():
    n = 50
    mm, kk, cg = dense(n, 0.3)
    cg = cg + 0.01 * kk
    a = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.inv(mm) @ kk, -np.linalg.inv(mm) @ cg]])
    y0 = np.concatenate([np.sin(np.arange(n) * 0.3), np.zeros(n)])
    free = {
        "model": {"masses": masses(n), "springs": springs(n, 0.3),
                  "rayleigh": {"alpha": 0.0, "beta": 0.01}},
        "initial": {"displacement": y0[:n].tolist()},
        "time": {"start": 0.0, "end": 99.99, "samples": 10_000},
    }

    def expm_stepping():
        phi = sla.expm(a * 0.01)
        ys = np.empty((10_000, 2 * n))
        y = y0
        for i in range(10_000):
            ys[i] = y
            y = phi @ y
        return ys

    return (
        "damped free response, 50 DOFs x 1e4 samples",
        lambda c: c.mdof_free_response(**free),
        expm_stepping,
    )


def json_share(port, extrema, repeat=REPEAT):
    """The server's part of a JSON answer, end to end: the sweep of
    issue 19 (200 DOFs x 1000 frequencies, every DOF), with its resonances
    and anti-resonances (`extrema`) or its curves alone, posted with
    http.client; from sending the request to its last byte (the server's
    part: parse, compute, write, send), then Python's json.loads of it
    (the client's)."""
    n = 200
    body = json.dumps({
        "model": {"masses": masses(n), "springs": springs(n),
                  "rayleigh": {"alpha": 0.01, "beta": 0.01}},
        "force": {"amplitude": [1.0] + [0.0] * (n - 1)},
        "frequencies": {"unit": "rad_s", "start": 0.01, "end": 3.007, "points": 1000},
        "extrema": extrema,
    }).encode()
    runs = []
    for _ in range(repeat + 1):
        conn = http.client.HTTPConnection("127.0.0.1", port)
        t0 = time.perf_counter()
        conn.request("POST", "/v1/mdof/sweep", body, {"Content-Type": "application/json"})
        raw = conn.getresponse().read()
        t1 = time.perf_counter()
        json.loads(raw)
        t2 = time.perf_counter()
        conn.close()
        runs.append(((t1 - t0) * 1e3, (t2 - t1) * 1e3, len(raw)))
    runs = sorted(runs[1:], key=lambda r: r[0] + r[1])
    server, client, size = runs[len(runs) // 2]
    return server, client, size




def main():
    with timing.serve(BIN) as url:
        port = int(url.rsplit(":", 1)[1])
        arrow, plain = Client(url, arrow=True), Client(url, arrow=False)
        print("| case | service, Arrow | service, JSON | scipy in-process | Arrow / scipy | JSON / scipy |")
        print("| --- | --- | --- | --- | --- | --- |")
        for name, service, scipy_side in cases():
            s = median_ms(scipy_side)
            t_arrow = median_ms(lambda: service(arrow))
            t_json = median_ms(lambda: service(plain), max(3, REPEAT // 2))
            print(f"| {name} | {t_arrow:.1f} ms | {t_json:.1f} ms | {s:.1f} ms "
                  f"| {t_arrow / s:.2f}x | {t_json / s:.2f}x |", flush=True)
        print()
        for extrema, what in [(True, "with its extrema"), (False, "curves alone")]:
            server_ms, client_ms, size = json_share(port, extrema)
            print(f"JSON sweep answer, {what} ({size / 1e6:.1f} MB): request to last byte "
                  f"{server_ms:.1f} ms, json.loads {client_ms:.1f} ms; the server's part "
                  f"{server_ms / (server_ms + client_ms):.0%} of the total", flush=True)


if __name__ == "__main__":
    main()
