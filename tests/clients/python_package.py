"""The Python client package (clients/python) against a running server.

Usage: python python_package.py BASE_URL [AUTH_URL]

For every operation of the OpenAPI document: the client has a method whose
parameters are the request's fields (required ones without a default), and
its answer to the operation's example, through Arrow and through JSON, is
the server's plain JSON answer (fetched here with urllib) with its numeric
arrays as numpy arrays. Then problems, Arrow request bodies, and, given
AUTH_URL (an instance started with --auth-tokens ci-token), the bearer
token. Prints
"python package: N passed, 0 failed" when all pass.
"""

import inspect
import json
import math
import pathlib
import sys
import urllib.request

import numpy as np

from vibration_client import Client, ProblemError

ROOT = pathlib.Path(__file__).resolve().parents[2]
BASE = sys.argv[1]
passed = 0


def ok(what):
    global passed
    passed += 1
    print(f"ok {passed} - {what}")


def same(a, b, at=""):
    """Deep equality of answers; numpy arrays equal entry by entry (NaN
    equal to NaN), plain JSON arrays compared to numpy ones."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        assert a.shape == b.shape, f"{at}: shapes {a.shape} and {b.shape}"
        assert np.array_equal(a, b, equal_nan=True), f"{at}: {a[:5]} vs {b[:5]}"
    elif isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), f"{at}: keys {list(a)} vs {list(b)}"
        for k in a:
            same(a[k], b[k], f"{at}/{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), f"{at}: {a!r:.200} vs {b!r:.200}"
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{at}/{i}")
    elif isinstance(a, float) and isinstance(b, float) and math.isnan(a):
        assert math.isnan(b), at
    else:
        assert a == b, f"{at}: {a!r} vs {b!r}"


def plain_json(path, body):
    req = urllib.request.Request(
        BASE + path, data=json.dumps(body).encode(),
        headers={"content-type": "application/json"})
    return json.load(urllib.request.urlopen(req))


doc = json.load(open(ROOT / "openapi" / "openapi.json"))
schemas = doc["components"]["schemas"]


def resolve(s):
    while "$ref" in s:
        s = schemas[s["$ref"].split("/")[-1]]
    return s


def request_fields(op):
    s = resolve(op["requestBody"]["content"]["application/json"]["schema"])
    shapes = [resolve(a) for a in s.get("oneOf", [s])]
    names = {k for a in shapes for k in a.get("properties", {})}
    required = set.intersection(*(set(a.get("required", [])) for a in shapes))
    return names, required


arrow, plain = Client(BASE, arrow=True), Client(BASE, arrow=False)
operations = [(p, i["post"]) for p, i in doc["paths"].items() if "post" in i]
for path, op in operations:
    oid = op["operationId"]
    method = getattr(Client, oid, None)
    assert method is not None, f"no method for {oid}"
    params = list(inspect.signature(method).parameters.values())[1:]
    names, required = request_fields(op)
    assert {p.name for p in params} == names, f"{oid}: {[p.name for p in params]} vs {names}"
    without_default = {p.name for p in params if p.default is inspect.Parameter.empty}
    assert without_default == required, f"{oid}: required {without_default} vs {required}"
    example = json.load(open(ROOT / "examples" / "requests" / f"{oid}.json"))
    truth = plain_json(path, example)
    for client in (arrow, plain):
        same(getattr(client, oid)(**example), truth, oid)
    ok(f"{oid}: fields as documented; Arrow and JSON answers are the JSON answer")

# a long sweep through Arrow: its columns arrive as numpy arrays
sweep = json.load(open(ROOT / "examples" / "requests" / "mdof_sweep.json"))
sweep["frequencies"] = {"unit": "rad_s", "start": 0.1, "end": 3, "points": 5000}
a = arrow.mdof_sweep(**sweep)
assert isinstance(a["responses"][0]["amplitude"], np.ndarray)
assert a["responses"][0]["amplitude"].shape == (5000,)
same(a, plain_json("/v1/mdof/sweep", sweep), "mdof_sweep 5000")
ok("a 5000-point sweep through Arrow is the JSON answer")

# problems: a typed exception with the problem details
try:
    plain.sdof_properties(system={"mass": -1, "stiffness": 1})
    raise AssertionError("no ProblemError")
except ProblemError as e:
    assert e.status == 422 and e.errors[0]["pointer"] == "/system/mass", e.problem
    assert e.type.endswith("invalid-request"), e.type
ok("a 422 is a ProblemError naming the field")

# an Arrow request body (a long record) answers like its JSON twin
t = np.arange(20_000) / 1000.0
y = np.exp(-0.3 * t) * np.cos(2 * np.pi * 5 * t)
signal = {"sample_rate_hz": 1000, "values": y}
assert Client._arrow_body({"signal": signal}) is not None, "not sent as Arrow"
same(arrow.signal_features(signal=signal), plain.signal_features(signal=signal), "features")
decay = {"signal": {"sample_rate_hz": 1000, "displacement": y}}
same(arrow.identify_free_decay(**decay), plain.identify_free_decay(**decay), "decay")
# records per DOF: each row its own column /forces/values/k
chain = {"masses": [1.0, 2.0, 1.5], "springs": [{"dofs": [0], "stiffness": 100.0, "damping": 0.5},
                                               {"dofs": [0, 1], "stiffness": 80.0}, {"dofs": [1, 2], "stiffness": 60.0}]}
forces = {"sample_rate": {"hz": 1000}, "dofs": [2, 0], "values": np.vstack([np.sin(t[:5000]), np.cos(3 * t[:5000])])}
sent = Client._arrow_body({"model": chain, "forces": forces})
assert sent is not None and b"/forces/values/1" in sent, "records per DOF not sent as columns"
same(arrow.mdof_response(model=chain, forces=forces, outputs=[1]), plain.mdof_response(model=chain, forces=forces, outputs=[1]), "forces")
# a large model as a spring table of numpy arrays (NaN: to the ground):
# masses and springs differ in length, so they go as list columns
n = 3000
i = np.concatenate([[0], np.arange(n - 1), [n - 1]])
j = np.concatenate([[np.nan], np.arange(1, n), [np.nan]])
big = {"masses": 1.0 + (np.arange(n) % 7) / 7.0,
       "springs": {"i": i, "j": j, "stiffness": 1.0 + (np.arange(n + 1) % 3)}}
sent = Client._arrow_body({"model": big, "modes": 3})
assert sent is not None and b"/model/springs/j" in sent, "the spring table not sent as columns"
listed = {"masses": big["masses"].tolist(),
          "springs": [{"dofs": [int(a)] if b != b else [int(a), int(b)], "stiffness": float(k)}
                      for a, b, k in zip(i, j, big["springs"]["stiffness"])]}
same(arrow.modal(model=big, modes=3), plain_json("/v1/modal", {"model": listed, "modes": 3}), "spring table")
same(plain.modal(model=big, modes=3), plain_json("/v1/modal", {"model": listed, "modes": 3}), "spring table json")
ok("Arrow request bodies answer like JSON ones")

# a universal file (tests/api/fixtures/chain3.uff, written by pyuff) with
# the rest of the request as keywords: the answer of the same file posted
# by hand, and the chain's three modes
uff = ROOT / "tests" / "api" / "fixtures" / "chain3.uff"
by_hand = urllib.request.urlopen(urllib.request.Request(
    BASE + "/v1/identify/frf", data=b'# request: {"modes": 3}\n' + uff.read_bytes(),
    headers={"content-type": "text/x-uff"}))
truth = json.load(by_hand)
for client in (arrow, plain):
    same(client.post_uff("/v1/identify/frf", uff, modes=3), truth, "post_uff")
    same(client.post_uff("/v1/identify/frf", uff.read_text(), modes=3), truth, "post_uff text")
assert len(truth["modes"]) == 3, truth
try:
    plain.post_uff("/v1/identify/operational", uff)
    raise AssertionError("no ProblemError")
except ProblemError as e:
    assert e.status == 422 and "function type 4" in e.detail, e.problem
ok("a universal file is posted with the request's other fields")

# the bearer token of an instance with authentication on
if len(sys.argv) > 2:
    AUTH = sys.argv[2]
    system = {"mass": 1.0, "stiffness": 4.0}
    got = Client(AUTH, token="ci-token").sdof_properties(system=system)
    assert got["natural_frequency"]["rad_s"] == 2.0, got
    for client in (Client(AUTH), Client(AUTH, token="not-the-token")):
        try:
            client.sdof_properties(system=system)
            raise AssertionError("no ProblemError")
        except ProblemError as e:
            assert e.status == 401 and e.type.endswith("unauthorized"), e.problem
    ok("the token is sent; without it, or with a wrong one, a 401 ProblemError")

print(f"python package: {passed} passed, 0 failed")
