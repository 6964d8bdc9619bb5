"""The shock response spectrum of a record of 10^5 samples on 200 natural
frequencies (issue 22): the service end to end from Python (the record as
JSON and as an Arrow body, the answer as JSON), against numpy/scipy in this
process computing the same spectrum with Smallwood's ramp-invariant filter
(ISO 18431-4) by `scipy.signal.lfilter`, one call a frequency over the
record and a free-vibration tail (how pyyeti and endaq compute it), and
against the same filter vectorised over the frequencies in numpy (a Python
loop over the samples). Prints the medians, the ratios service / numpy and
the largest difference between the two spectra.

Usage (a virtualenv with numpy, scipy and pyarrow):
    python benches/spectrum_numpy.py target/release/vibration-service [repeats]
"""

import json
import sys
import urllib.request

import numpy as np
import pyarrow as pa
from scipy import signal

import timing

BIN = sys.argv[1]
REPEAT = int(sys.argv[2]) if len(sys.argv) > 2 else 7
FS, N, FREQS, Q = 10_000.0, 100_000, 200, 10.0



def median_ms(f, repeat=REPEAT):
    return timing.median_ms(f, repeat)


def record():
    """A decaying multi-tone shock of N samples starting at 0."""
    t = np.arange(N) / FS
    rng = np.random.default_rng(7)
    a = np.zeros(N)
    for f, d in zip(rng.uniform(5, 900, 12), rng.uniform(2, 30, 12)):
        a += 100 * np.exp(-d * t) * np.sin(2 * np.pi * f * t)
    return a


def smallwood(fn, zeta, dt):
    """b, a of the ramp-invariant filter of ẍ for natural frequency fn."""
    wn = 2 * np.pi * fn
    big_a, big_b = zeta * wn * dt, wn * np.sqrt(1 - zeta**2) * dt
    e = np.exp(-big_a)
    sb = np.sin(big_b) / big_b
    b = np.array([1 - e * sb, 2 * e * (sb - np.cos(big_b)), e * e - e * sb])
    a = np.array([np.ones_like(e), -2 * e * np.cos(big_b), e * e])
    return b, a


def srs_lfilter(a, freqs):
    """maximax with a tail of two periods of the lowest frequency."""
    tail = np.zeros(int(2 * FS / freqs[0]))
    x = np.concatenate([a, tail])
    out = np.empty(len(freqs))
    for i, f in enumerate(freqs):
        b, den = smallwood(f, 0.5 / Q, 1 / FS)
        y = signal.lfilter(b, den, x)
        out[i] = np.abs(y).max()
    return out


def srs_vectorised(a, freqs):
    """The same filter stepped over the samples, all frequencies at once."""
    b, den = smallwood(np.asarray(freqs), 0.5 / Q, 1 / FS)
    y1 = y2 = np.zeros(len(freqs))
    x1 = x2 = 0.0
    hi = np.zeros(len(freqs))
    for x in a:
        y = -den[1] * y1 - den[2] * y2 + b[0] * x + b[1] * x1 + b[2] * x2
        hi = np.maximum(hi, np.abs(y))
        y2, y1, x2, x1 = y1, y, x1, x
    return hi




def post(url, data, content_type):
    req = urllib.request.Request(url, data=data, headers={"content-type": content_type})
    return json.load(urllib.request.urlopen(req))


def main():
    with timing.serve(BIN) as base:
        url = base + "/v1/spectrum/shock"
        a = record()
        grid = {"unit": "hz", "start": 1, "end": 1000, "points": FREQS, "spacing": "log"}
        freqs = np.geomspace(1, 1000, FREQS)
        body = {"record": {"sample_rate_hz": FS, "values": a.tolist()}, "frequencies": grid, "q": Q}
        rest = {"record": {"sample_rate_hz": FS}, "frequencies": grid, "q": Q}
        schema = pa.schema(
            [pa.field("/record/values", pa.float64())],
            metadata={"vibration.request": json.dumps(rest)},
        )

        def json_call():
            return post(url, json.dumps(body).encode(), "application/json")

        def arrow_call():
            sink = pa.BufferOutputStream()
            with pa.ipc.new_stream(sink, schema) as w:
                w.write_batch(pa.record_batch([pa.array(a)], schema=schema))
            return post(url, sink.getvalue().to_pybytes(), "application/vnd.apache.arrow.stream")

        service = np.array(arrow_call()["maximax"])
        numpy = srs_lfilter(a, freqs)
        diff = np.max(np.abs(service - numpy) / numpy)
        t_json = median_ms(json_call)
        t_arrow = median_ms(arrow_call)
        t_lfilter = median_ms(lambda: srs_lfilter(a, freqs))
        t_vector = median_ms(lambda: srs_vectorised(a, freqs), repeat=1)
        print(f"service, JSON record:  {t_json:8.1f} ms")
        print(f"service, Arrow record: {t_arrow:8.1f} ms")
        print(f"scipy lfilter a frequency: {t_lfilter:8.1f} ms")
        print(f"numpy vectorised over frequencies: {t_vector:8.1f} ms")
        print(
            f"ratio service / lfilter: JSON {t_json / t_lfilter:.2f}, Arrow {t_arrow / t_lfilter:.2f};"
            f" service (Arrow) / numpy vectorised {t_arrow / t_vector:.3f}"
        )
        print(f"largest relative difference of the maximax: {diff:.2e}")


if __name__ == "__main__":
    main()
