"""Calls every operation of the service through a Python client generated
from openapi/openapi.json by openapi-python-client, as a user would.

Usage: python tests/clients/python_client.py <generated client dir> <base url>

For each operation: the request example of the spec is parsed into the
generated request model (`Model.from_dict`), sent with the generated
`sync_detailed`, and the answer must be 200 and parse into the generated
model of its 200 response (not None, not a Problem). Prints one line per
operation and "python client: N passed, M failed".
"""

import importlib
import inspect
import json
import pkgutil
import sys
import typing

client_dir, base_url = sys.argv[1], sys.argv[2]
sys.path.insert(0, client_dir)

import vibration_service_client as pkg  # noqa: E402
from vibration_service_client import Client  # noqa: E402
from vibration_service_client.models.problem import Problem  # noqa: E402

spec = json.load(open("openapi/openapi.json"))
examples = {}
for path, item in spec["paths"].items():
    for method, op in item.items():
        body = op.get("requestBody", {}).get("content", {}).get("application/json", {})
        examples[op["operationId"]] = (method, path, body.get("example"))

def parse_as_one_of(candidates, example):
    """The example parsed into the first model that takes it whole."""
    errors = []
    for c in candidates:
        try:
            body = c.from_dict(example)
        except (KeyError, TypeError, ValueError) as e:
            errors.append(f"{c.__name__}: {e!r}")
            continue
        if body.to_dict() == example:
            return body
        errors.append(f"{c.__name__}: does not round-trip")
    raise AssertionError("the example fits no model: " + "; ".join(errors))


client = Client(base_url=base_url, raise_on_unexpected_status=False, timeout=30)
passed, failed = 0, []
api = importlib.import_module("vibration_service_client.api")
modules = []
for tag in pkgutil.iter_modules(api.__path__):
    tag_pkg = importlib.import_module(f"vibration_service_client.api.{tag.name}")
    for m in pkgutil.iter_modules(tag_pkg.__path__):
        modules.append((m.name, importlib.import_module(f"{tag_pkg.__name__}.{m.name}")))

missing = set(examples) - {name for name, _ in modules}
for name in sorted(missing):
    failed.append(f"{name}: no generated function")

for name, mod in sorted(modules):
    method, path, example = examples[name]
    try:
        kwargs = {"client": client}
        hints = typing.get_type_hints(mod.sync_detailed)
        if "body" in hints:
            model = hints["body"]
            # a oneOf body is a Union: the example is one of its shapes
            candidates = [c for c in (typing.get_args(model) or (model,)) if hasattr(c, "from_dict")]
            kwargs["body"] = parse_as_one_of(candidates, example)
        response = mod.sync_detailed(**kwargs)
        if response.status_code != 200:
            raise AssertionError(f"status {response.status_code}: {response.content[:300]!r}")
        parsed = response.parsed
        if name != "metrics" and (parsed is None or isinstance(parsed, Problem)):
            raise AssertionError(f"answer not parsed into its model: {response.content[:300]!r}")
        passed += 1
        print(f"ok   {method.upper()} {path} -> {type(parsed).__name__}")
    except Exception as e:  # noqa: BLE001 - every failure is reported
        failed.append(f"{method.upper()} {path}: {type(e).__name__}: {e}")
        print(f"FAIL {method.upper()} {path}: {type(e).__name__}: {e}")

print(f"python client: {passed} passed, {len(failed)} failed")
sys.exit(1 if failed else 0)
