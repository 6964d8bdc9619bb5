"""`/v1/identify/frf-estimate` against scipy.signal on the same data and
settings: a seeded random force through a discrete resonator
(`scipy.signal.lfilter`) plus noise on the response, then the answer's
input and output densities against `welch`, its H1 against
`csd(x, y) / welch(x)`, its H2 against `welch(y) / csd(y, x)` and its
coherence against `coherence`, for the rectangular, Hann and flat-top
windows, with and without detrending and at two overlaps.

Usage: python tests/clients/scipy_frf.py http://127.0.0.1:PORT
Prints "scipy frf: N passed, 0 failed" when every case agrees.
"""

import json
import sys
import urllib.request

import numpy as np
from scipy import signal

BASE = sys.argv[1]
FS = 200.0
SCIPY_WINDOW = {"rectangular": "boxcar", "hann": "hann", "flat_top": "flattop"}


def post(body):
    req = urllib.request.Request(
        BASE + "/v1/identify/frf-estimate",
        data=json.dumps(body).encode(),
        headers={"content-type": "application/json"},
    )
    return json.load(urllib.request.urlopen(req))


def records():
    rng = np.random.default_rng(2026)
    x = rng.standard_normal(20_000) + 0.2
    # a lightly damped resonance at 20 Hz and a zero at DC
    r, w = 0.98, 2 * np.pi * 20 / FS
    y = signal.lfilter([1.0, -1.0], [1.0, -2 * r * np.cos(w), r * r], x)
    return x, y + 0.05 * rng.standard_normal(len(y))


def agree(name, got, want):
    got, want = np.asarray(got), np.asarray(want)
    err = np.max(np.abs(got - want)) / np.max(np.abs(want))
    if not err < 1e-9:
        raise AssertionError(f"{name}: relative difference {err:.3g}")


def case(x, y, window, overlap, detrend):
    nperseg = 512
    noverlap = int(np.floor(overlap * nperseg))
    common = {"sample_rate": {"hz": FS}, "inputs": [x.tolist()], "outputs": [y.tolist()],
              "segment": nperseg, "overlap": overlap, "window": {"kind": window},
              "detrend": detrend}
    h1 = post(common)
    h2 = post({**common, "estimator": "h2"})
    kw = dict(fs=FS, window=SCIPY_WINDOW[window], nperseg=nperseg, noverlap=noverlap,
              detrend="constant" if detrend else False)
    f, pxx = signal.welch(x, **kw)
    _, pyy = signal.welch(y, **kw)
    _, pxy = signal.csd(x, y, **kw)
    _, pyx = signal.csd(y, x, **kw)
    _, coh = signal.coherence(x, y, **kw)
    # the bins the service kept (it leaves out those without input power)
    keep = np.searchsorted(f, h1["frequency_hz"])
    agree("frequencies", h1["frequency_hz"], f[keep])
    agree("input psd", h1["input_psd"][0], pxx[keep])
    agree("output psd", h1["output_psd"][0], pyy[keep])
    agree("coherence", h1["coherence"][0], coh[keep])
    for name, answer, want in [("H1", h1, pxy / pxx), ("H2", h2, pyy / pyx)]:
        r = answer["frf"][0]["responses"][0]
        agree(name, np.array(r["re"]) + 1j * np.array(r["im"]), want[keep])
    assert h1["averages"] == (len(x) - nperseg) // (nperseg - noverlap) + 1, h1["averages"]


def main():
    x, y = records()
    passed = failed = 0
    for window in ["rectangular", "hann", "flat_top"]:
        for overlap, detrend in [(0.5, False), (0.25, True)]:
            try:
                case(x, y, window, overlap, detrend)
                passed += 1
            except AssertionError as e:
                failed += 1
                print(f"FAIL {window}, overlap {overlap}, detrend {detrend}: {e}")
    print(f"scipy frf: {passed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
