"""compose.yaml and the Prometheus configuration, without an engine.

usage: check_compose.py COMPOSE_SCHEMA BINARY

  1. compose.yaml against the Compose specification's JSON schema (the one
     docker-compose 1.29.2 validates with), strictly: unknown keys are
     errors;
  2. its service against the Dockerfile and the binary: built from the
     Dockerfile, every environment variable one the binary reads, the
     Prometheus target's port the --metrics-bind port, the image of
     Prometheus pinned by digest, its configuration a file of the
     repository that `promtool check config` accepts;
  3. the binary started with the service's environment (binds moved to free
     loopback ports) and Prometheus (Debian's) with that configuration (the
     target moved likewise): Prometheus scrapes it, `up` is 1 and the
     service's metrics are in its database.
Prints one line per check and "compose: N passed, 0 failed".
"""

import json
import re
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request
from pathlib import Path

import jsonschema
import yaml

ROOT = Path(__file__).resolve().parents[2]
passed = 0


def ok(what):
    global passed
    passed += 1
    print(f"ok: {what}")


def fail(what):
    print(f"FAIL: {what}")
    print(f"compose: {passed} passed, 1 failed")
    sys.exit(1)


def check(cond, what):
    ok(what) if cond else fail(what)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def get_json(url):
    try:
        with urllib.request.urlopen(url, timeout=5) as r:
            return json.load(r)
    except OSError:
        return None


def main():
    schema_path, binary = sys.argv[1:]
    compose = yaml.safe_load((ROOT / "compose.yaml").read_text())
    schema = json.loads(Path(schema_path).read_text())
    errors = sorted(jsonschema.Draft201909Validator(schema).iter_errors(compose),
                    key=lambda e: list(e.path))
    check(not errors, "compose.yaml is valid against the Compose specification"
          + "".join(f"\n  {list(e.path)}: {e.message}" for e in errors))

    service = compose["services"]["vibration-service"]
    check(service["build"] in (".", {"context": "."}) and (ROOT / "Dockerfile").exists(),
          "the service is built from the repository's Dockerfile")
    help_text = subprocess.run([binary, "--help"], capture_output=True, text=True,
                               check=True).stdout
    known = set(re.findall(r"\[env: ([A-Z0-9_]+)=", help_text))
    env = service["environment"]
    unknown = sorted(set(env) - known)
    check(not unknown, f"every environment variable is one the binary reads (unknown: {unknown})")
    published = {p.rsplit(":", 1)[-1] for p in service["ports"]}
    check(env["VIBRATION_BIND"].rsplit(":", 1)[-1] in published,
          f"VIBRATION_BIND's port is published ({service['ports']})")

    prom = compose["services"]["prometheus"]
    check(re.search(r"@sha256:[0-9a-f]{64}$", prom["image"]) is not None,
          f"Prometheus's image is pinned by digest ({prom['image']})")
    host, _, inside = prom["volumes"][0].partition(":")
    config_path = ROOT / host
    check(config_path.is_file() and inside.split(":")[0] in " ".join(prom["command"]),
          f"Prometheus's configuration is {host}, mounted where its command reads it")
    out = subprocess.run(["promtool", "check", "config", str(config_path)],
                         capture_output=True, text=True)
    check(out.returncode == 0, "promtool check config accepts it" + ("" if out.returncode == 0 else out.stdout + out.stderr))
    config = yaml.safe_load(config_path.read_text())
    (job,) = config["scrape_configs"]
    (target,) = job["static_configs"][0]["targets"]
    check(target == f"vibration-service:{env['VIBRATION_METRICS_BIND'].rsplit(':', 1)[-1]}"
          and job.get("metrics_path", "/metrics") == "/metrics",
          f"it scrapes /metrics at {target}, the service's --metrics-bind port")

    with tempfile.TemporaryDirectory() as tmp:
        api, metrics, prom_port = free_port(), free_port(), free_port()
        run_env = dict(env, VIBRATION_BIND=f"127.0.0.1:{api}",
                       VIBRATION_METRICS_BIND=f"127.0.0.1:{metrics}")
        config["scrape_configs"][0]["static_configs"][0]["targets"] = [f"127.0.0.1:{metrics}"]
        config["global"]["scrape_interval"] = "1s"
        local = Path(tmp) / "prometheus.yml"
        local.write_text(yaml.safe_dump(config))
        server = subprocess.Popen([binary], env=run_env, stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL)
        prometheus = subprocess.Popen(
            ["prometheus", f"--config.file={local}", f"--storage.tsdb.path={tmp}/data",
             f"--web.listen-address=127.0.0.1:{prom_port}"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            query = f"http://127.0.0.1:{prom_port}/api/v1/query?query="
            deadline, up, workers = time.time() + 60, None, None
            while time.time() < deadline:
                up = get_json(query + urllib.parse.quote(f'up{{job="{job["job_name"]}"}}'))
                workers = get_json(query + "vibration_worker_processes")
                if (up and up["data"]["result"] and up["data"]["result"][0]["value"][1] == "1"
                        and workers and workers["data"]["result"]):
                    break
                time.sleep(0.5)
            check(up and up["data"]["result"] and up["data"]["result"][0]["value"][1] == "1",
                  f"Prometheus scrapes the service: up = {up and up['data']['result']}")
            value = float(workers["data"]["result"][0]["value"][1]) if workers and workers["data"]["result"] else 0
            check(value == float(env["VIBRATION_WORKERS"]),
                  f"vibration_worker_processes in Prometheus is {value}, the configured workers")
        finally:
            for p in (prometheus, server):
                p.terminate()
                try:
                    p.wait(timeout=40)
                except subprocess.TimeoutExpired:
                    p.kill()
    print(f"compose: {passed} passed, 0 failed")


if __name__ == "__main__":
    main()
