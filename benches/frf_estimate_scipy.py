"""FRF estimation against scipy.signal (issue 23): a force and a response
record of 10^6 samples each, Hann segments of 4096 samples at half
overlap, the service end to end from Python (the records as an Arrow
body, the answer as an Arrow stream: H1, coherence and both densities)
against what a scipy user calls for the same answer in this process:
`csd(x, y)`, `welch(x)`, `welch(y)` (H1 = Pxy/Pxx, coherence
|Pxy|²/(Pxx Pyy)). Prints the medians, the ratio service / scipy and the
largest difference between the two H1.

Usage (a virtualenv with numpy, scipy and pyarrow):
    python benches/frf_estimate_scipy.py target/release/vibration-service [repeats]
"""

import json
import sys
import urllib.request

import numpy as np
import pyarrow as pa
from scipy import signal

import timing

BIN = sys.argv[1]
REPEAT = int(sys.argv[2]) if len(sys.argv) > 2 else 5
ARROW = "application/vnd.apache.arrow.stream"
FS, N, SEGMENT = 1000.0, 1_000_000, 4096


def records():
    rng = np.random.default_rng(5)
    x = rng.standard_normal(N)
    r, w = 0.99, 2 * np.pi * 50 / FS
    y = signal.lfilter([1.0], [1.0, -2 * r * np.cos(w), r * r], x)
    return x, y + 0.01 * rng.standard_normal(N)


def service_call(url, x, y):
    rest = {"sample_rate": {"hz": FS}, "segment": SEGMENT, "overlap": 0.5}
    schema = pa.schema([pa.field("/inputs/0", pa.float64()), pa.field("/outputs/0", pa.float64())],
                       metadata={"vibration.request": json.dumps(rest)})
    sink = pa.BufferOutputStream()
    with pa.ipc.new_stream(sink, schema) as w:
        w.write_batch(pa.record_batch([pa.array(x), pa.array(y)], schema=schema))
    req = urllib.request.Request(url, data=sink.getvalue().to_pybytes(),
                                 headers={"content-type": ARROW, "accept": ARROW})
    return pa.ipc.open_stream(urllib.request.urlopen(req).read()).read_all()


def scipy_call(x, y):
    kw = dict(fs=FS, window="hann", nperseg=SEGMENT, noverlap=SEGMENT // 2, detrend=False)
    f, pxy = signal.csd(x, y, **kw)
    _, pxx = signal.welch(x, **kw)
    _, pyy = signal.welch(y, **kw)
    return f, pxy / pxx, np.abs(pxy) ** 2 / (pxx * pyy), pxx, pyy


def main():
    with timing.serve(BIN) as base:
        x, y = records()
        url = base + "/v1/identify/frf-estimate"
        table = service_call(url, x, y)
        f, h1, _, _, _ = scipy_call(x, y)
        got = table.column("re_frf0_output0").to_numpy() + 1j * table.column("im_frf0_output0").to_numpy()
        keep = np.searchsorted(f, table.column("frequency_hz").to_numpy())
        diff = np.max(np.abs(got - h1[keep])) / np.max(np.abs(h1))
        ts = timing.median_ms(lambda: service_call(url, x, y), REPEAT)
        tp = timing.median_ms(lambda: scipy_call(x, y), REPEAT)
        print(f"FRF estimate, 2 x 10^6 samples: service {ts:.1f} ms, scipy {tp:.1f} ms, "
              f"ratio {ts / tp:.2f}, largest difference {diff:.1e}")


if __name__ == "__main__":
    main()
