"""Universal files written by pyuff, posted as `text/x-uff` bodies.

- FRFs: the receptances of a fixed-free chain of three unit masses and
  unit springs with Rayleigh damping C = 0.03 M + 0.02 K, force at the
  first mass, every mass measured, 391 frequencies from 0.01 to 0.4 Hz,
  written by pyuff as datasets 58 (FRF, complex double, displacement over
  excitation force). `/v1/identify/frf` must answer the file exactly as the
  same numbers (read back by pyuff) in JSON, and find the chain's natural
  frequencies (the square roots of K's eigenvalues) within 1e-4.
- Time records: two seeded white forces (excitation force) and three
  filtered responses (acceleration) at 1000 samples/s, written by pyuff.
  `/v1/identify/frf-estimate` (forces as inputs, accelerations as
  outputs, quantity acceleration) and `/v1/identify/operational` (the
  responses alone) must answer each file exactly as the same records in
  JSON; a force record sent to `/v1/identify/operational` is a 422; one
  of the responses alone answers `/v1/signal/features` as in JSON.

`--fixture PATH` writes the FRF file only (tests/api/fixtures/chain3.uff,
which tests/api/uff.rs posts).

Usage: python tests/clients/uff_files.py http://127.0.0.1:PORT
Prints "uff files: N passed, 0 failed" when every case holds.
"""

import json
import os
import sys
import tempfile
import urllib.error
import urllib.request

import numpy as np
import pyuff
from scipy import signal

ALPHA, BETA, N = 0.03, 0.02, 3
F0, DF, POINTS = 0.01, 0.001, 391
FS = 1000.0


def chain_stiffness(n):
    k = 2.0 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
    k[-1, -1] = 1.0
    return k


def chain_receptances(f_hz):
    """X/F0 at every mass: (K - w^2 M + i w (alpha M + beta K))^-1 e0."""
    k = chain_stiffness(N)
    out = []
    for f in f_hz:
        w = 2 * np.pi * f
        z = k - w * w * np.eye(N) + 1j * w * (ALPHA * np.eye(N) + BETA * k)
        out.append(np.linalg.solve(z, np.eye(N)[:, 0]))
    return np.array(out).T


def dataset(func_type, node, ordinate, data, spacing, inc, ref_node=0, minimum=0.0):
    return pyuff.prepare_58(
        func_type=func_type, rsp_node=node, rsp_dir=3, ref_node=ref_node, ref_dir=3,
        ord_data_type=6 if np.iscomplexobj(data) else 4, data=data,
        x=minimum + inc * np.arange(len(data)), abscissa_spacing=spacing,
        abscissa_min=minimum, abscissa_inc=inc, abscissa_spec_data_type=18 if func_type == 4 else 17,
        ordinate_spec_data_type=ordinate, orddenom_spec_data_type=13 if func_type == 4 else 0,
        id1=f"node {node}")


def write(path, sets):
    if os.path.exists(path):
        os.remove(path)
    pyuff.UFF(path).write_sets(sets, mode="add")


def write_frf_file(path):
    f = F0 + DF * np.arange(POINTS)
    h = chain_receptances(f)
    write(path, [dataset(4, j + 1, 8, h[j], 1, DF, ref_node=1, minimum=F0) for j in range(N)])


def read(path):
    return pyuff.UFF(path).read_sets()


def post(base, path, body, content_type="application/json"):
    data = body if isinstance(body, bytes) else json.dumps(body).encode()
    req = urllib.request.Request(base + path, data=data, headers={"content-type": content_type})
    try:
        with urllib.request.urlopen(req, timeout=120) as r:
            return r.status, json.load(r)
    except urllib.error.HTTPError as e:
        return e.code, json.load(e)


def post_file(base, path, file, request):
    text = f"# request: {json.dumps(request)}\n".encode() + open(file, "rb").read()
    return post(base, path, text, "text/x-uff")


def same(a, b, what):
    if json.dumps(a, sort_keys=True) != json.dumps(b, sort_keys=True):
        raise AssertionError(f"{what}: the file's answer differs from JSON's\n{a}\n{b}")


def frf_case(base, tmp):
    path = os.path.join(tmp, "frf.uff")
    write_frf_file(path)
    sets = read(path)
    frf = {"unit": "hz", "quantity": "displacement", "frequency": list(map(float, sets[0]["x"])),
           "responses": [{"re": list(s["data"].real), "im": list(s["data"].imag)} for s in sets]}
    request = {"modes": N}
    status, from_file = post_file(base, "/v1/identify/frf", path, request)
    assert status == 200, from_file
    status, from_json = post(base, "/v1/identify/frf", {**request, "frf": frf})
    assert status == 200, from_json
    same(from_file, from_json, "/v1/identify/frf")
    truth = np.sort(np.sqrt(np.linalg.eigvalsh(chain_stiffness(N))))
    found = [m["natural_frequency"]["rad_s"] for m in from_file["modes"]]
    err = np.max(np.abs(np.array(found) / truth - 1))
    assert err < 1e-4, (found, truth)
    print(f"frf: {N} modes, worst natural frequency error {err:.1e}")


def records_case(base, tmp):
    rng = np.random.default_rng(23)
    samples = 8192
    forces = rng.standard_normal((2, samples))
    b, a = signal.butter(2, [0.05, 0.2], btype="band")
    responses = [signal.lfilter(b, a, forces[0] + (j + 1) * 0.3 * forces[1]) for j in range(3)]
    path = os.path.join(tmp, "records.uff")
    write(path, [dataset(1, j + 1, 13, forces[j], 1, 1 / FS) for j in range(2)]
          + [dataset(1, j + 10, 12, responses[j], 1, 1 / FS) for j in range(3)])
    sets = read(path)
    rate = {"hz": 1 / float(sets[0]["abscissa_inc"])}
    inputs = [list(s["data"]) for s in sets[:2]]
    outputs = [list(s["data"]) for s in sets[2:]]
    request = {"segment": 1024}
    status, from_file = post_file(base, "/v1/identify/frf-estimate", path, request)
    assert status == 200, from_file
    body = {**request, "sample_rate": rate, "inputs": inputs, "outputs": outputs,
            "quantity": "acceleration"}
    status, from_json = post(base, "/v1/identify/frf-estimate", body)
    assert status == 200, from_json
    same(from_file, from_json, "/v1/identify/frf-estimate")
    print(f"frf-estimate: {len(from_file['frf'])} inputs x {len(outputs)} outputs as in JSON")

    status, refused = post_file(base, "/v1/identify/operational", path, {})
    assert status == 422 and "force record" in json.dumps(refused), refused
    only = os.path.join(tmp, "responses.uff")
    write(only, [dataset(1, j + 10, 12, responses[j], 1, 1 / FS) for j in range(3)])
    request = {"method": {"kind": "ssi", "block_rows": 20}}
    status, from_file = post_file(base, "/v1/identify/operational", only, request)
    assert status == 200, from_file
    status, from_json = post(base, "/v1/identify/operational",
                             {**request, "sample_rate": rate, "outputs": outputs})
    assert status == 200, from_json
    same(from_file, from_json, "/v1/identify/operational")
    print(f"operational: {len(from_file['modes'])} modes as in JSON")

    one = os.path.join(tmp, "one.uff")
    write(one, [dataset(1, 10, 12, responses[0], 1, 1 / FS)])
    status, from_file = post_file(base, "/v1/signal/features", one, {})
    assert status == 200, from_file
    status, from_json = post(base, "/v1/signal/features",
                             {"signal": {"sample_rate_hz": rate["hz"], "values": outputs[0]}})
    assert status == 200, from_json
    same(from_file, from_json, "/v1/signal/features")
    print("signal features: one record as in JSON")


def main():
    if sys.argv[1] == "--fixture":
        write_frf_file(sys.argv[2])
        return
    base = sys.argv[1].rstrip("/")
    passed = failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        for case in (frf_case, records_case):
            try:
                case(base, tmp)
                passed += 1
            except Exception as e:  # noqa: BLE001 - every failure is reported
                print(f"FAIL {case.__name__}: {e}")
                failed += 1
    print(f"uff files: {passed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
