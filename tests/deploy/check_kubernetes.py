"""The Kubernetes manifests against the Kubernetes schemas and the binary.

usage: check_kubernetes.py KUBECTL BINARY KUSTOMIZATION...

For each kustomization (the base and every overlay) it renders the
manifests with `kubectl kustomize` and checks:
  1. every resource strictly against the Kubernetes 1.33 schemas
     (kubernetes-validate --strict: unknown fields are errors); the
     ServiceMonitor, a custom resource, against prometheus-operator's types
     (tsc: no excess property) and validators (servicemonitor.mjs);
  2. that they agree with one another and with the binary: every env
     variable is one the binary reads (`--help`), the bind ports are the
     named container ports, the probes reach /health and /ready on them,
     the selectors select the pods, the grace period outlasts the drain
     time plus the shutdown grace, the memory limit holds every worker's
     budget, the workers follow the CPU limit, and the pod runs as non-root
     with a read-only root, no capabilities and the runtime's seccomp
     profile;
  3. that the binary, started with the container's environment (binds moved
     to free loopback ports, files it names written to a scratch folder),
     answers each probe 200 on the port the probe names, and /metrics on
     the metrics port alone, then stops on SIGTERM within its grace.
Prints one line per check and "deploy: N passed, 0 failed"; exits 1 on a
failure, naming the resource and the field.
"""

import json
import math
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
KUBERNETES_VERSION = "1.33.0"
REQUIRED_KINDS = {
    "Deployment",
    "Service",
    "HorizontalPodAutoscaler",
    "PodDisruptionBudget",
    "NetworkPolicy",
    "ServiceMonitor",
}
# The server and the idle workers, beside the workers' budgets
# (docs/OPERATIONS.md, "Sizing").
OVERHEAD_BYTES = 256 << 20

passed = 0


def ok(what):
    global passed
    passed += 1
    print(f"ok: {what}")


def fail(what):
    print(f"FAIL: {what}")
    print(f"deploy: {passed} passed, 1 failed")
    sys.exit(1)


def check(cond, what):
    if cond:
        ok(what)
    else:
        fail(what)


def quantity_bytes(q):
    """A memory quantity ("2304Mi", "2Gi", "1G", "1000") in bytes."""
    units = {"Ki": 1 << 10, "Mi": 1 << 20, "Gi": 1 << 30, "Ti": 1 << 40,
             "k": 10**3, "M": 10**6, "G": 10**9, "T": 10**12}
    m = re.fullmatch(r"([0-9.]+)([A-Za-z]*)", str(q))
    return float(m.group(1)) * units.get(m.group(2), 1)


def quantity_cpus(q):
    """A CPU quantity ("2", "1500m") in CPUs."""
    q = str(q)
    return float(q[:-1]) / 1000 if q.endswith("m") else float(q)


def binary_env_names(binary):
    text = subprocess.run([binary, "--help"], capture_output=True, text=True,
                          check=True).stdout
    return set(re.findall(r"\[env: ([A-Z0-9_]+)=", text))


def binary_default(binary, name):
    """The default of the flag read from env `name`, from `--help`."""
    text = subprocess.run([binary, "--help"], capture_output=True, text=True,
                          check=True).stdout
    for block in re.split(r"\n(?=\s+--)", text):
        if f"[env: {name}=" in block:
            m = re.search(r"\[default: ([^\]]*)\]", block)
            return m.group(1) if m else None
    return None


def labels_match(selector, labels, what):
    check(bool(selector) and all(labels.get(k) == v for k, v in selector.items()),
          f"{what} selects the pods ({selector})")


def render(kubectl, kustomization):
    out = subprocess.run([kubectl, "kustomize", kustomization],
                         capture_output=True, text=True)
    if out.returncode != 0:
        fail(f"kubectl kustomize {kustomization}: {out.stderr}")
    return out.stdout, [d for d in yaml.safe_load_all(out.stdout) if d]


def validate_schemas(name, text, docs, scratch):
    path = scratch / f"{name}.yaml"
    path.write_text(text)
    validator = Path(sys.executable).parent / "kubernetes-validate"
    out = subprocess.run([str(validator), "--strict", "-k", KUBERNETES_VERSION,
                          "--quiet", str(path)], capture_output=True, text=True)
    errors = [l for l in (out.stdout + out.stderr).splitlines()
              if not l.startswith("WARN") or "ServiceMonitor" not in l]
    check(out.returncode == 0 and not errors,
          f"{name}: every built-in resource valid against Kubernetes "
          f"{KUBERNETES_VERSION} (strict)" + ("" if not errors else f": {errors}"))
    monitors = [d for d in docs if d["kind"] == "ServiceMonitor"]
    ts = HERE / "generated" / f"{name}.ts"
    ts.parent.mkdir(exist_ok=True)
    ts.write_text(
        'import type { IServiceMonitor } from '
        '"@kubernetes-models/prometheus-operator/monitoring.coreos.com/v1/ServiceMonitor";\n'
        + "".join(f"export const monitor{i}: IServiceMonitor = {json.dumps(m)};\n"
                  for i, m in enumerate(monitors)))
    tsc = subprocess.run(["npx", "--no-install", "tsc", "--noEmit", "--strict",
                          "--module", "nodenext", "--moduleResolution", "nodenext",
                          str(ts)], cwd=HERE, capture_output=True, text=True)
    check(tsc.returncode == 0,
          f"{name}: ServiceMonitor has only prometheus-operator's fields (tsc)"
          + ("" if tsc.returncode == 0 else f":\n{tsc.stdout}{tsc.stderr}"))
    node = subprocess.run(["node", "servicemonitor.mjs"], cwd=HERE,
                          input=json.dumps(monitors), capture_output=True, text=True)
    check(node.returncode == 0,
          f"{name}: ServiceMonitor valid (prometheus-operator's validator)"
          + ("" if node.returncode == 0 else f": {node.stdout}{node.stderr}"))


def env_of(container):
    return {e["name"]: e for e in container.get("env", [])}


def check_agreement(name, docs, binary):
    kinds = {d["kind"]: d for d in docs}
    check(REQUIRED_KINDS <= set(kinds),
          f"{name}: has {sorted(REQUIRED_KINDS)} (missing {sorted(REQUIRED_KINDS - set(kinds))})")
    dep, svc = kinds["Deployment"], kinds["Service"]
    pod = dep["spec"]["template"]
    pod_labels = pod["metadata"]["labels"]
    spec = pod["spec"]
    (c,) = spec["containers"]
    env = env_of(c)
    ports = {p["name"]: p["containerPort"] for p in c["ports"]}

    check(dep["spec"].get("replicas", 1) >= 2, f"{name}: at least 2 replicas")
    labels_match(dep["spec"]["selector"]["matchLabels"], pod_labels, f"{name}: Deployment")

    known = binary_env_names(binary)
    unknown = sorted(set(env) - known)
    check(not unknown, f"{name}: every env variable is one the binary reads (unknown: {unknown})")
    for var, port in [("VIBRATION_BIND", "http"), ("VIBRATION_METRICS_BIND", "metrics")]:
        value = env.get(var, {}).get("value", "")
        check(value.rsplit(":", 1)[-1] == str(ports.get(port)),
              f"{name}: {var}={value!r} is container port {port!r} ({ports.get(port)})")

    for probe, path in [("startupProbe", "/health"), ("livenessProbe", "/health"),
                        ("readinessProbe", "/ready")]:
        get = c.get(probe, {}).get("httpGet", {})
        check(get.get("path") == path and get.get("port") in ports,
              f"{name}: {probe} GETs {path} on a named container port ({get})")

    grace = float(env.get("VIBRATION_SHUTDOWN_GRACE_SECS", {}).get("value")
                  or binary_default(binary, "VIBRATION_SHUTDOWN_GRACE_SECS"))
    drain = float(env.get("VIBRATION_DRAIN_SECS", {}).get("value")
                  or binary_default(binary, "VIBRATION_DRAIN_SECS"))
    pre_stop = c.get("lifecycle", {}).get("preStop", {}).get("sleep", {}).get("seconds", 0)
    term = spec.get("terminationGracePeriodSeconds", 30)
    check(term > pre_stop + drain + grace,
          f"{name}: terminationGracePeriodSeconds {term} > preStop {pre_stop} + drain "
          f"{drain} + shutdown grace {grace}")

    limits, requests = c["resources"]["limits"], c["resources"]["requests"]
    check({"cpu", "memory"} <= set(limits) and {"cpu", "memory"} <= set(requests),
          f"{name}: CPU and memory requests and limits set")
    workers_ref = env.get("VIBRATION_WORKERS", {}).get("valueFrom", {}).get("resourceFieldRef", {})
    check(workers_ref.get("resource") == "limits.cpu"
          and workers_ref.get("containerName") == c["name"],
          f"{name}: VIBRATION_WORKERS follows the CPU limit (one BLAS thread each)")
    workers = math.ceil(quantity_cpus(limits["cpu"]))
    budget = float(env.get("VIBRATION_MEMORY_BUDGET_BYTES", {}).get("value")
                   or binary_default(binary, "VIBRATION_MEMORY_BUDGET_BYTES"))
    need = workers * budget + OVERHEAD_BYTES
    check(quantity_bytes(limits["memory"]) >= need,
          f"{name}: memory limit {limits['memory']} holds {workers} workers x "
          f"{budget / 2**20:.0f} MiB + {OVERHEAD_BYTES >> 20} MiB")

    psc, csc = spec.get("securityContext", {}), c.get("securityContext", {})
    check(psc.get("runAsNonRoot") is True and psc.get("runAsUser") == 65532
          and psc.get("seccompProfile", {}).get("type") == "RuntimeDefault",
          f"{name}: pod runs as non-root uid 65532 with RuntimeDefault seccomp")
    check(csc.get("readOnlyRootFilesystem") is True
          and csc.get("allowPrivilegeEscalation") is False
          and csc.get("capabilities", {}).get("drop") == ["ALL"],
          f"{name}: read-only root, no privilege escalation, all capabilities dropped")

    labels_match(svc["spec"]["selector"], pod_labels, f"{name}: Service")
    targets = {p["targetPort"] for p in svc["spec"]["ports"]}
    check(targets <= set(ports), f"{name}: Service targets named container ports {targets}")
    hpa = kinds["HorizontalPodAutoscaler"]["spec"]
    check(hpa["scaleTargetRef"] == {"apiVersion": "apps/v1", "kind": "Deployment",
                                    "name": dep["metadata"]["name"]}
          and hpa["minReplicas"] >= 2
          and any(m.get("resource", {}).get("name") == "cpu" for m in hpa["metrics"]),
          f"{name}: the HPA scales the Deployment on CPU from 2 replicas")
    labels_match(kinds["PodDisruptionBudget"]["spec"]["selector"]["matchLabels"], pod_labels,
                 f"{name}: PodDisruptionBudget")
    netpol = kinds["NetworkPolicy"]["spec"]
    labels_match(netpol["podSelector"]["matchLabels"], pod_labels, f"{name}: NetworkPolicy")
    allowed = {p["port"] for rule in netpol.get("ingress", []) for p in rule.get("ports", [])}
    check(allowed == set(ports), f"{name}: NetworkPolicy admits exactly the container ports {allowed}")
    monitor = kinds["ServiceMonitor"]["spec"]
    labels_match(monitor["selector"]["matchLabels"], svc["metadata"]["labels"],
                 f"{name}: ServiceMonitor (the Service)")
    svc_ports = {p["name"]: p["targetPort"] for p in svc["spec"]["ports"]}
    check(all(svc_ports.get(e["port"]) == "metrics" and e.get("path") == "/metrics"
              for e in monitor["endpoints"]),
          f"{name}: ServiceMonitor scrapes /metrics on the metrics port")
    return c, workers


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def status(url):
    try:
        with urllib.request.urlopen(url, timeout=5) as r:
            return r.status, r.read().decode()
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode()
    except OSError:
        return None, ""


def run_with_container_env(name, c, workers, binary, scratch):
    env = {"PATH": os.environ.get("PATH", "")}
    moved = {}
    for var, e in env_of(c).items():
        if "valueFrom" in e:
            env[var] = str(workers)  # the only reference: limits.cpu, rounded up
            continue
        value = e["value"]
        if var in ("VIBRATION_BIND", "VIBRATION_METRICS_BIND"):
            port = free_port()
            moved[int(value.rsplit(":", 1)[-1])] = port
            value = f"127.0.0.1:{port}"
        elif var.endswith("_FILE"):
            path = scratch / f"{name}-{Path(value).name}"
            path.write_text("deploy-check-token\n")
            value = str(path)
        env[var] = value
    ports = {p["name"]: moved[p["containerPort"]] for p in c["ports"]}
    proc = subprocess.Popen([binary], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 30
        while status(f"http://127.0.0.1:{ports['http']}/health")[0] != 200:
            if proc.poll() is not None or time.time() > deadline:
                fail(f"{name}: the binary with the container's env did not start: "
                     f"{proc.stderr.read() if proc.poll() is not None else 'timeout'}")
            time.sleep(0.1)
        for probe in ("startupProbe", "livenessProbe", "readinessProbe"):
            get = c[probe]["httpGet"]
            code, body = status(f"http://127.0.0.1:{ports[get['port']]}{get['path']}")
            check(code == 200, f"{name}: {probe} {get['path']} on port {get['port']} answers {code}")
        code, body = status(f"http://127.0.0.1:{ports['metrics']}/metrics")
        check(code == 200 and "vibration_worker_processes" in body,
              f"{name}: /metrics on the metrics port answers {code}")
        code, _ = status(f"http://127.0.0.1:{ports['http']}/metrics")
        # 404, or 401 first with authentication on
        check(code in (401, 404), f"{name}: /metrics not served on the API port ({code})")
        proc.send_signal(signal.SIGTERM)
        grace = float(env.get("VIBRATION_SHUTDOWN_GRACE_SECS", 30))
        drain = float(env.get("VIBRATION_DRAIN_SECS", 0))
        try:
            rc = proc.wait(timeout=drain + grace + 5)
        except subprocess.TimeoutExpired:
            rc = None
        check(rc == 0, f"{name}: SIGTERM stops it within drain + grace (exit {rc})")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def main():
    kubectl, binary, *kustomizations = sys.argv[1:]
    with tempfile.TemporaryDirectory() as tmp:
        scratch = Path(tmp)
        for kustomization in kustomizations:
            name = Path(kustomization).name
            text, docs = render(kubectl, kustomization)
            ok(f"{name}: kubectl kustomize renders {len(docs)} resources")
            validate_schemas(name, text, docs, scratch)
            c, workers = check_agreement(name, docs, binary)
            run_with_container_env(name, c, workers, binary, scratch)
    print(f"deploy: {passed} passed, 0 failed")


if __name__ == "__main__":
    main()
