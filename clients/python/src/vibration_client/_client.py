"""The transport: JSON or Arrow IPC over one HTTP/1.1 connection, answers
rebuilt as JSON-shaped dictionaries with numpy arrays, problems raised."""

from __future__ import annotations

import http.client
import json
import os
from typing import Any, Optional, Union
from urllib.parse import urlsplit

import numpy as np

from ._operations import Operations

try:  # optional: Arrow answers and bodies
    import pyarrow
    import pyarrow.ipc
except ImportError:  # pragma: no cover - exercised where pyarrow is absent
    pyarrow = None

ARROW = "application/vnd.apache.arrow.stream"
UFF = "text/x-uff"
# arrays at least this long go into an Arrow request body as columns
ARROW_BODY_FROM = 1024


class ProblemError(Exception):
    """An RFC 9457 problem answered by the service (4xx or 5xx).

    `status`, `type`, `title`, `detail`; `errors` lists `{pointer, message,
    rule?}` per bad field; `problem` is the whole answer."""

    def __init__(self, status: int, problem: dict[str, Any]):
        self.status = status
        self.problem = problem
        self.type = problem.get("type", "")
        self.title = problem.get("title", "")
        self.detail = problem.get("detail", "")
        self.errors = problem.get("errors", [])
        super().__init__(f"{status} {self.title}: {self.detail}")


class Client(Operations):
    """A client of one vibration-service instance.

    `arrow`: use Arrow IPC answers and bodies (default: when pyarrow is
    installed). `timeout`: seconds per request. `token`: the bearer token of
    an instance started with --auth-tokens (sent as `Authorization: Bearer`)."""

    def __init__(
        self,
        base_url: str = "http://127.0.0.1:8080",
        *,
        arrow: Optional[bool] = None,
        timeout: float = 60.0,
        token: Optional[str] = None,
    ):
        url = urlsplit(base_url)
        if url.scheme not in ("http", "https"):
            raise ValueError(f"not an http(s) URL: {base_url!r}")
        self._https = url.scheme == "https"
        self._host = url.hostname or "127.0.0.1"
        self._port = url.port
        self._prefix = url.path.rstrip("/")
        self._timeout = timeout
        self._auth = {"authorization": f"Bearer {token}"} if token else {}
        if arrow and pyarrow is None:
            raise ImportError("arrow=True needs pyarrow: pip install 'vibration-client[arrow]'")
        self.arrow = pyarrow is not None if arrow is None else arrow
        self._conn: Optional[http.client.HTTPConnection] = None

    def close(self) -> None:
        """Closes the connection (a later call opens a new one)."""
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def health(self) -> dict[str, Any]:
        """Liveness and build facts (`GET /health`)."""
        return self._request("GET", "/health", None, {})[1]

    # -- transport ---------------------------------------------------------

    def _connection(self) -> http.client.HTTPConnection:
        if self._conn is None:
            cls = http.client.HTTPSConnection if self._https else http.client.HTTPConnection
            self._conn = cls(self._host, self._port, timeout=self._timeout)
        return self._conn

    def _request(
        self, method: str, path: str, body: Optional[bytes], headers: dict[str, str]
    ) -> tuple[str, Any]:
        """Sends one request (once more on a connection the server closed);
        returns (content type, body: JSON or bytes); raises ProblemError."""
        for attempt in (0, 1):
            conn = self._connection()
            try:
                conn.request(
                    method, self._prefix + path, body=body, headers={**self._auth, **headers}
                )
                res = conn.getresponse()
                data = res.read()
                break
            except (http.client.RemoteDisconnected, ConnectionResetError, BrokenPipeError):
                self.close()
                if attempt:
                    raise
        ctype = (res.getheader("content-type") or "").split(";")[0].strip()
        if res.status >= 400:
            try:
                problem = json.loads(data)
            except ValueError:
                problem = {"title": res.reason, "detail": data[:500].decode(errors="replace")}
            raise ProblemError(res.status, problem)
        if ctype == ARROW:
            return ctype, data
        return ctype, json.loads(data) if data else None

    def _post(
        self, path: str, fields: dict[str, Any], columnar: bool = False, records: bool = False
    ) -> dict[str, Any]:
        """POSTs the request of `fields` (None left out) and returns the
        answer as a JSON-shaped dictionary with numpy arrays."""
        request = {k: v for k, v in fields.items() if v is not None}
        headers = {"accept": ARROW if (columnar and self.arrow) else "application/json"}
        body = self._arrow_body(request) if (records and self.arrow) else None
        if body is not None:
            headers["content-type"] = ARROW
        else:
            body = json.dumps(request, default=_plain).encode()
            headers["content-type"] = "application/json"
        ctype, answer = self._request("POST", path, body, headers)
        if ctype == ARROW:
            return _from_arrow(answer)
        return _arrays(answer)

    def post_uff(self, path: str, uff: Union[str, bytes, os.PathLike], **request: Any) -> dict[str, Any]:
        """POSTs a universal file of datasets 58 (ASCII; a path, or its text
        or bytes) to an operation that takes one (`/v1/identify/frf`,
        `/v1/identify/frf-estimate`, `/v1/identify/operational`, and with
        one record `/v1/signal/features`, `/v1/identify/free-decay`,
        `/v1/spectrum/shock`, `/v1/spectrum/response`), the rest
        of the request as keywords (sent on its `# request:` line); returns
        the answer as the operation's method does."""
        if isinstance(uff, os.PathLike) or (isinstance(uff, str) and "\n" not in uff):
            with open(uff, "rb") as f:
                uff = f.read()
        text = uff.encode() if isinstance(uff, str) else uff
        fields = {k: v for k, v in request.items() if v is not None}
        body = f"# request: {json.dumps(fields, default=_plain)}\n".encode() + text
        headers = {"content-type": UFF, "accept": ARROW if self.arrow else "application/json"}
        ctype, answer = self._request("POST", path, body, headers)
        if ctype == ARROW:
            return _from_arrow(answer)
        return _arrays(answer)

    @staticmethod
    def _arrow_body(request: dict[str, Any]) -> Optional[bytes]:
        """The request as an Arrow body: its long numeric arrays as columns
        named by their JSON pointers (NaN for null), the rest as JSON; None
        when it has no such arrays. Arrays of one length are plain columns
        of one record batch; of different lengths (a model's masses and
        springs), list columns of one row, each row its array."""
        found: list[tuple[str, np.ndarray]] = []
        rest = _take_long_arrays(request, "", found)
        if not found:
            return None
        metadata = {"vibration.request": json.dumps(rest, default=_plain)}
        if len({len(a) for _, a in found}) == 1:
            schema = pyarrow.schema([pyarrow.field(p, pyarrow.float64()) for p, _ in found], metadata=metadata)
            columns = [pyarrow.array(a) for _, a in found]
        else:
            kind = pyarrow.large_list(pyarrow.float64())
            schema = pyarrow.schema([pyarrow.field(p, kind) for p, _ in found], metadata=metadata)
            columns = [
                pyarrow.LargeListArray.from_arrays(np.array([0, len(a)], dtype=np.int64), pyarrow.array(a))
                for _, a in found
            ]
        batch = pyarrow.record_batch(columns, schema=schema)
        sink = pyarrow.BufferOutputStream()
        with pyarrow.ipc.new_stream(sink, schema) as writer:
            writer.write_batch(batch)
        return sink.getvalue().to_pybytes()


def _plain(x: Any) -> Any:
    """JSON for numpy values: NaN in a float array is null (as in answers,
    where null comes back as NaN)."""
    if isinstance(x, np.ndarray):
        if x.dtype.kind == "f" and np.isnan(x).any():
            return [None if v != v else v for v in x.tolist()]
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"{type(x).__name__} is not JSON serializable")


def _escape(token: str) -> str:
    return token.replace("~", "~0").replace("/", "~1")


def _take_long_arrays(value: Any, pointer: str, found: list) -> Any:
    """`value` without its numeric arrays of ARROW_BODY_FROM entries or more,
    which go to `found` as (pointer, float64 array)."""
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            p = f"{pointer}/{_escape(str(k))}"
            arr = _long_numbers(v)
            rows = None if arr is not None else _long_rows(v)
            if arr is not None:
                found.append((p, arr))
            elif rows is not None:
                # every item goes, in order: the server appends them back
                found.extend((f"{p}/{i}", r) for i, r in enumerate(rows))
            else:
                out[k] = _take_long_arrays(v, p, found)
        return out
    if isinstance(value, (list, tuple)) and not _is_numbers(value):
        # items stay in place (an index must not move): only dicts inside
        return [
            _take_long_arrays(v, f"{pointer}/{i}", found) if isinstance(v, dict) else v
            for i, v in enumerate(value)
        ]
    return value


def _long_rows(v: Any) -> Optional[list]:
    """The rows of a list of long numeric arrays, or of a 2-D numeric numpy
    array (records per DOF, say), each to be a column; None otherwise."""
    if isinstance(v, np.ndarray):
        if v.ndim == 2 and v.shape[0] > 0 and v.dtype.kind in "iuf" and v.shape[1] >= ARROW_BODY_FROM:
            return [row.astype(np.float64) for row in v]
        return None
    if isinstance(v, (list, tuple)) and v and not _is_numbers(v):
        rows = [_long_numbers(x) for x in v]
        if all(r is not None for r in rows):
            return rows
    return None


def _is_numbers(v: Any) -> bool:
    return all(isinstance(x, (int, float, np.number)) and not isinstance(x, bool) for x in v)


def _long_numbers(v: Any) -> Optional[np.ndarray]:
    if isinstance(v, np.ndarray) and v.ndim == 1 and v.dtype.kind in "iuf":
        return v.astype(np.float64, copy=False) if len(v) >= ARROW_BODY_FROM else None
    if isinstance(v, (list, tuple)) and len(v) >= ARROW_BODY_FROM and _is_numbers(v):
        return np.asarray(v, dtype=np.float64)
    return None


def _arrays(value: Any) -> Any:
    """A JSON value with each array of numbers (and nulls) as a numpy
    array: int64 when all are integers, else float64 with NaN for null."""
    if isinstance(value, dict):
        return {k: _arrays(v) for k, v in value.items()}
    if isinstance(value, list):
        if all(v is None or (isinstance(v, (int, float)) and not isinstance(v, bool)) for v in value):
            if value and all(isinstance(v, int) for v in value):
                return np.asarray(value, dtype=np.int64)
            return np.asarray([np.nan if v is None else v for v in value], dtype=np.float64)
        return [_arrays(v) for v in value]
    return value


def _from_arrow(data: bytes) -> dict[str, Any]:
    """An Arrow answer as its JSON answer: the rest from the schema
    metadata, each column put at its `pointer` (making objects, or lists
    before an index, where there is nothing or null)."""
    table = pyarrow.ipc.open_stream(data).read_all()
    meta = table.schema.metadata or {}
    answer = _arrays(json.loads(meta.get(b"vibration.answer", b"{}")))
    for field, column in zip(table.schema, table.columns):
        pointer = (field.metadata or {}).get(b"pointer")
        if pointer is None:
            continue
        array = column.to_numpy() if column.null_count == 0 else column.to_numpy(zero_copy_only=False)
        _put(answer, pointer.decode(), array)
    return answer


def _put(root: Any, pointer: str, value: Any) -> None:
    tokens = [t.replace("~1", "/").replace("~0", "~") for t in pointer.split("/")[1:]]
    at = root
    for k, token in enumerate(tokens):
        last = k + 1 == len(tokens)
        fresh = [] if (not last and tokens[k + 1].isdigit()) else {}
        if isinstance(at, list):
            i = int(token)
            if i == len(at):
                at.append(fresh)
            if last:
                at[i] = value
                return
            if at[i] is None or (isinstance(at[i], np.ndarray) and at[i].size == 0):
                at[i] = fresh
            at = at[i]
        else:
            if last:
                at[token] = value
                return
            if at.get(token) is None or (isinstance(at[token], np.ndarray) and at[token].size == 0):
                at[token] = fresh
            at = at[token]
