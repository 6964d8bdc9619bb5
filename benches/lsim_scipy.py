"""Time-history responses against `scipy.signal.lsim` (issue 22): an SDOF
system under a force record of 10^6 samples, and a 100-DOF chain under a
force record of 10^4 samples (every DOF's displacement and velocity;
the service adds the accelerations), the
service end to end from Python (the record as an Arrow body, the answer
as an Arrow stream) against lsim in this process with the same
first-order hold (`interp=True`). Prints the medians, the ratios service /
lsim and the largest difference between the two answers.

Usage (a virtualenv with numpy, scipy and pyarrow):
    python benches/lsim_scipy.py target/release/vibration-service [repeats]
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



def median_ms(f, repeat=REPEAT):
    return timing.median_ms(f, repeat)




def arrow_call(url, rest, values):
    schema = pa.schema([pa.field("/load/values", pa.float64())],
                       metadata={"vibration.request": json.dumps(rest)})
    sink = pa.BufferOutputStream()
    with pa.ipc.new_stream(sink, schema) as w:
        w.write_batch(pa.record_batch([pa.array(values)], schema=schema))
    req = urllib.request.Request(url, data=sink.getvalue().to_pybytes(),
                                 headers={"content-type": ARROW, "accept": ARROW})
    return pa.ipc.open_stream(urllib.request.urlopen(req).read()).read_all()


def record(n, fs):
    t = np.arange(n) / fs
    rng = np.random.default_rng(3)
    u = np.convolve(rng.standard_normal(n), np.ones(8) / 8, mode="same")
    u[0] = 0.0
    return t, u


def sdof_case(base):
    m, k, c, fs, n = 2.0, 8e4, 40.0, 10_000.0, 1_000_000
    t, u = record(n, fs)
    rest = {"system": {"mass": m, "stiffness": k, "damping": c},
            "load": {"kind": "record", "sample_rate": {"hz": fs}}}
    sys_ = signal.StateSpace([[0, 1], [-k / m, -c / m]], [[0], [1 / m]], [[1, 0]], [[0]])
    service = lambda: arrow_call(base + "/v1/sdof/response", rest, u)
    scipy = lambda: signal.lsim(sys_, u, t, interp=True)
    x = service().column("displacement").to_numpy()
    _, y, _ = scipy()
    return "SDOF, 10^6 samples", median_ms(service), median_ms(scipy), np.max(np.abs(x - y)) / np.max(np.abs(y))


def chain_case(base):
    n, fs, samples = 100, 1000.0, 10_000
    masses = [1.0 + (i % 5) / 5 for i in range(n)]
    springs = [{"dofs": [0], "stiffness": 2e4, "damping": 2.0}]
    springs += [{"dofs": [i, i + 1], "stiffness": 1e4, "damping": 1.0} for i in range(n - 1)]
    mm = np.diag(masses)
    kk = np.zeros((n, n))
    cc = np.zeros((n, n))
    for s in springs:
        d = s["dofs"]
        for mat, v in ((kk, s["stiffness"]), (cc, s.get("damping", 0.0))):
            if len(d) == 1:
                mat[d[0], d[0]] += v
            else:
                i, j = d
                mat[i, i] += v
                mat[j, j] += v
                mat[i, j] -= v
                mat[j, i] -= v
    minv = np.linalg.inv(mm)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ kk, -minv @ cc]])
    p = np.zeros(n)
    p[n - 1] = 1.0
    b = np.concatenate([np.zeros(n), minv @ p])[:, None]
    t, u = record(samples, fs)
    rest = {"model": {"masses": masses, "springs": springs}, "distribution": p.tolist(),
            "load": {"kind": "record", "sample_rate": {"hz": fs}}}
    sys_ = signal.StateSpace(a, b, np.eye(2 * n), np.zeros((2 * n, 1)))
    service = lambda: arrow_call(base + "/v1/mdof/response", rest, u)
    scipy = lambda: signal.lsim(sys_, u, t, interp=True)
    x = service().column("displacement_dof50").to_numpy()
    _, y, _ = scipy()
    return "100 DOFs, 10^4 samples", median_ms(service), median_ms(scipy), np.max(np.abs(x - y[:, 50])) / np.max(np.abs(y[:, 50]))


CASES = (sdof_case, chain_case)


def main():
    # the answer-size check counts an answer as JSON (25 bytes a number):
    # the SDOF case's 9·10^6 numbers need more than the default 128 MiB
    with timing.serve(BIN, "--max-answer-bytes", "300000000") as base:
        for case in CASES:
            name, ts, tl, diff = case(base)
            print(f"{name}: service {ts:.1f} ms, lsim {tl:.1f} ms, ratio {ts / tl:.2f}, largest difference {diff:.1e}")


if __name__ == "__main__":
    main()
