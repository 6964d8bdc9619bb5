"""Operational modal analysis against pyOMA2 (issue 23): the displacements
of a 5-DOF unit chain (C = 0.03 M + 0.02 K, ζ 2.7–5.3 %) under seeded
independent white forces on every mass, 65 536 samples at 2 Hz (exact
zero-order-hold stepping of the state equations). Covariance-driven SSI
(30 block rows, orders up to 40) and EFDD (segments of 4096 samples) by
the service end to end from Python (JSON body and answer) against
pyOMA2's `SSI(method="cov")` and `EFDD` with the same settings in this
process, pyOMA2 given the true natural frequencies to pick (`mpe`: SSI
at order 40; EFDD's peak search within 0.005 Hz and bell within 0.02 Hz,
since its defaults, 0.1 and 1 Hz, span several of these modes). Prints
the medians, the ratio service / pyOMA2 and each side's worst errors
against the chain's closed-form modes.

Usage (a virtualenv with numpy, scipy and pyoma-2==1.4.3):
    python benches/operational_pyoma2.py target/release/vibration-service [repeats]
"""

import contextlib
import io
import json
import logging
import sys
import urllib.request
import warnings

import numpy as np
from scipy.linalg import expm

import timing

BIN = sys.argv[1]
REPEAT = int(sys.argv[2]) if len(sys.argv) > 2 else 5
N, FS, SAMPLES, ALPHA, BETA = 5, 2.0, 65_536, 0.03, 0.02
BLOCK_ROWS, MAX_ORDER, SEGMENT = 30, 40, 4096


def chain():
    k = 2.0 * np.eye(N) - np.eye(N, k=1) - np.eye(N, k=-1)
    k[-1, -1] = 1.0
    return k, ALPHA * np.eye(N) + BETA * k


def truth():
    k, _ = chain()
    wn = np.sort(np.sqrt(np.linalg.eigvalsh(k)))
    return wn / (2 * np.pi), ALPHA / (2 * wn) + BETA * wn / 2


def records():
    """x' = A x + B f with f held over each step: x_{k+1} = Φ x_k + Γ f_k."""
    k, c = chain()
    a = np.block([[np.zeros((N, N)), np.eye(N)], [-k, -c]])
    b = np.vstack([np.zeros((N, N)), np.eye(N)])
    m = expm(np.block([[a, b], [np.zeros((N, 3 * N))]]) / FS)
    phi, gamma = m[: 2 * N, : 2 * N], m[: 2 * N, 2 * N:]
    f = np.random.default_rng(7).standard_normal((SAMPLES, N))
    x = np.zeros(2 * N)
    y = np.empty((SAMPLES, N))
    for i in range(SAMPLES):
        y[i] = x[:N]
        x = phi @ x + gamma @ f[i]
    return y


def post(url, body):
    req = urllib.request.Request(url, data=json.dumps(body).encode(),
                                 headers={"content-type": "application/json"})
    return json.load(urllib.request.urlopen(req))


def service(base, y, method):
    body = {"sample_rate": {"hz": FS}, "outputs": y.T.tolist(), "modes": N, "method": method}
    r = post(base + "/v1/identify/operational", body)
    return (np.array([m["natural_frequency"]["hz"] for m in r["modes"]]),
            np.array([m["damping_ratio"] for m in r["modes"]]))


def pyoma2(y, kind, fn):
    from pyoma2.algorithms import EFDD, SSI
    from pyoma2.setup import SingleSetup

    quiet = contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO())
    with warnings.catch_warnings(), quiet[0], quiet[1]:
        warnings.simplefilter("ignore")
        setup = SingleSetup(y, fs=FS)
        if kind == "ssi":
            alg = SSI(name="ssi", method="cov", br=BLOCK_ROWS, ordmax=MAX_ORDER)
            setup.add_algorithms(alg)
            setup.run_by_name("ssi")
            setup.mpe("ssi", sel_freq=list(fn), order_in=MAX_ORDER)
        else:
            alg = EFDD(name="efdd", nxseg=SEGMENT, method_SD="per", pov=0.5)
            setup.add_algorithms(alg)
            setup.run_by_name("efdd")
            setup.mpe("efdd", sel_freq=list(fn), DF1=0.005, DF2=0.02)
    return np.asarray(alg.result.Fn), np.asarray(alg.result.Xi)


def worst(found, fn, xi):
    f, z = found
    return np.max(np.abs(f / fn - 1)), np.max(np.abs(z / xi - 1))


def main():
    logging.disable(logging.INFO)
    fn, xi = truth()
    y = records()
    cases = [("SSI", "ssi", {"kind": "ssi", "block_rows": BLOCK_ROWS, "max_order": MAX_ORDER}),
             ("EFDD", "efdd", {"kind": "fdd", "segment": SEGMENT})]
    print(f"{N}-DOF chain, {SAMPLES} samples x {N} channels; medians of {REPEAT}")
    print("| method | service | pyOMA2 | ratio | worst ωn, ζ errors (service) | (pyOMA2) |")
    print("| --- | --- | --- | --- | --- | --- |")
    with timing.serve(BIN) as base:
        for label, kind, method in cases:
            ours = service(base, y, method)
            theirs = pyoma2(y, kind, fn)
            t_service = timing.median_ms(lambda: service(base, y, method), REPEAT)
            t_pyoma = timing.median_ms(lambda: pyoma2(y, kind, fn), REPEAT)
            e1, e2 = worst(ours, fn, xi), worst(theirs, fn, xi)
            print(f"| {label} | {t_service:.0f} ms | {t_pyoma:.0f} ms | {t_service / t_pyoma:.2f} | "
                  f"{e1[0]:.2%}, {e1[1]:.1%} | {e2[0]:.2%}, {e2[1]:.1%} |")


if __name__ == "__main__":
    main()
