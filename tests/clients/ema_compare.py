"""`/v1/identify/frf` against sdypy-EMA on the same noisy FRFs.

A chain of n unit masses and unit springs (the last free), Rayleigh damping
C = 0.01 M + 0.01 K, scaled in time by 1000 so that its modes lie between
45 and 305 Hz, where sdypy-EMA's frequency windows work. The receptances
at every mass for a force at the first, at 400 frequencies, each point
times (1 + 0.02 (n1 + i n2)/sqrt 2) with seeded normal n1, n2. For n = 3
and 5 and several seeds:

- sdypy-EMA (LSCF to order 40, the poles closest to the true natural
  frequencies, LSFD constants) and the service (`"modes": n`) identify
  the same data;
- the service's worst damping error over all modes and seeds must be
  below EMA's, and meet issue 23's goal (zeta within 5 %, omega_n within
  0.1 %).

The truth is the model's eigenproblem: omega_n^2 the eigenvalues of K,
zeta = alpha/(2 omega_n) + beta omega_n/2 in the unscaled chain.

Usage: python tests/clients/ema_compare.py http://127.0.0.1:PORT
Prints "ema compare: N passed, 0 failed" when every case holds.
"""

import contextlib
import io
import json
import sys
import urllib.request
import warnings

import numpy as np
import sdypy.EMA as EMA

BASE = sys.argv[1]
SCALE = 1000.0
SEEDS = range(4)
NOISE = 0.02


def post(body):
    req = urllib.request.Request(
        BASE + "/v1/identify/frf",
        data=json.dumps(body).encode(),
        headers={"content-type": "application/json"},
    )
    return json.load(urllib.request.urlopen(req))


def chain(n):
    k = 2 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
    k[-1, -1] = 1
    return k


def truth(n):
    w = np.sqrt(np.sort(np.linalg.eigvalsh(chain(n))))
    return SCALE * w, 0.01 / (2 * w) + 0.01 * w / 2


def receptances(n, w, seed):
    k = SCALE**2 * chain(n)
    m = np.eye(n)
    c = 0.01 * SCALE * m + 0.01 * k / SCALE
    f = np.eye(n)[:, 0]
    h = np.array([np.linalg.solve(k - wk**2 * m + 1j * wk * c, f) for wk in w]).T
    rng = np.random.default_rng(seed)
    e = rng.standard_normal(h.shape) + 1j * rng.standard_normal(h.shape)
    return h * (1 + NOISE / np.sqrt(2) * e)


def ema(h, w, wn):
    f = w / (2 * np.pi)
    quiet = io.StringIO()
    with contextlib.redirect_stdout(quiet), contextlib.redirect_stderr(quiet):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = EMA.Model(frf=h, freq=f, lower=f[0], upper=f[-1],
                              pol_order_high=40, frf_type="receptance")
            model.get_poles(show_progress=False)
            model.select_closest_poles(wn / (2 * np.pi))
            model.get_constants(whose_poles="own", FRF_ind="all")
    return 2 * np.pi * np.asarray(model.nat_freq), np.asarray(model.nat_xi)


def service(h, w, n, refine=True):
    body = {
        "refine": refine,
        "frf": {
            "unit": "rad_s",
            "frequency": w.tolist(),
            "responses": [{"re": r.real.tolist(), "im": r.imag.tolist()} for r in h],
        },
        "modes": n,
    }
    modes = post(body)["modes"]
    wn = np.array([m["natural_frequency"]["rad_s"] for m in modes])
    z = np.array([m["damping_ratio"] for m in modes])
    zsd = np.array([m["damping_ratio_sd"] for m in modes])
    return wn, z, zsd


def main():
    passed, failed = 0, 0

    def check(ok, what):
        nonlocal passed, failed
        if ok:
            passed += 1
        else:
            failed += 1
            print("FAIL", what)

    w = np.arange(1, 401) * 0.006 * SCALE
    print("| chain | method | worst omega_n error | worst zeta error |")
    print("| --- | --- | --- | --- |")
    for n in (3, 5):
        wn, z = truth(n)
        worst = {"sdypy-EMA": [0.0, 0.0], "service": [0.0, 0.0],
                 "service, refine false": [0.0, 0.0]}
        for seed in SEEDS:
            h = receptances(n, w, seed)
            ew, ez = ema(h, w, wn)
            sw, sz, szsd = service(h, w, n)
            lw, lz, _ = service(h, w, n, refine=False)
            counts = (len(sw), len(lw), len(ew))
            check(counts == (n, n, n), f"{n}-DOF seed {seed}: mode counts {counts}")
            if counts != (n, n, n):
                continue
            check(np.all(szsd > 0), f"{n}-DOF seed {seed}: damping_ratio_sd {szsd}")
            for name, (fw, fz) in (("sdypy-EMA", (ew, ez)), ("service", (sw, sz)),
                                   ("service, refine false", (lw, lz))):
                worst[name][0] = max(worst[name][0], np.max(np.abs(fw / wn - 1)))
                worst[name][1] = max(worst[name][1], np.max(np.abs(fz / z - 1)))
        for name, (a, b) in worst.items():
            print(f"| {n}-DOF | {name} | {100 * a:.4f} % | {100 * b:.3f} % |")
        s, e = worst["service"], worst["sdypy-EMA"]
        check(s[0] < 1e-3 and s[1] < 0.05, f"{n}-DOF: the goal, service worst {s}")
        check(s[1] < e[1], f"{n}-DOF: service worst zeta error {s[1]} vs EMA's {e[1]}")
    print(f"ema compare: {passed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
