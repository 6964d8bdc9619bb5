"""Schemathesis hooks for .ci/run: the one rule of the service that JSON
Schema cannot state.

`positive_data_acceptance` lets a schema-valid request be answered 422
(.ci/schemathesis.toml, for every operation alike); this check then accepts
such a 422 only when its problem `type` is one of the cross-field rules the
operation documents in its `x-rules` extension (and in its description).
Any other rejection of schema-valid data -- a schema that promises more
than the server accepts -- still fails the run.
"""

import schemathesis

PREFIX = "urn:vibration-service:problem:"


@schemathesis.check
def rejections_of_valid_data_name_a_documented_rule(ctx, response, case):
    meta = case.meta
    if meta is None or not meta.generation.mode.is_positive:
        return None
    if response.status_code != 422:
        return None
    documented = case.operation.definition.raw.get("x-rules", [])
    try:
        problem = response.json()
    except ValueError:
        raise AssertionError("a 422 without a problem body")
    kind = problem.get("type", "")
    rule = kind[len(PREFIX):] if kind.startswith(PREFIX) else kind
    if rule not in documented:
        raise AssertionError(
            f"schema-valid data rejected as `{rule}`, not a documented rule "
            f"of this operation ({', '.join(documented) or 'none'}): "
            f"{problem.get('detail')}"
        )
    return None


ARROW = "application/vnd.apache.arrow.stream"
CSV = "text/csv"
UFF = "text/x-uff"


@schemathesis.hook
def filter_case(ctx, case):
    """Leaves out Arrow IPC, CSV and universal-file request bodies: an Arrow
    stream is binary with a layout (flatbuffer messages, columns named by
    JSON pointers), a CSV body a header of JSON pointers over rows of
    numbers, a universal file fixed-format datasets 58 between `-1` lines,
    and no JSON Schema can state any of them, so a generated string is never
    one and its 400 says nothing about the service. tests/api/arrow.rs,
    src/http/csv.rs, src/http/uff (with tests/api/operational.rs and
    tests/api/uff.rs) and tests/clients/uff_files.py (files written by
    pyuff) test those bodies; the JSON form of every such operation is
    still generated here."""
    return case.media_type not in (ARROW, CSV, UFF)
