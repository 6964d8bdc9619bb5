"""The Dockerfile's image, checked without a container engine.

usage: check_container.py BINARY LAPACK_DIR   (as root)

Reads the Dockerfile and checks:
  1. the build stage's context: the files its COPY lines take (less
     .dockerignore) are enough to build. The dependency layer's stub sources,
     made by the Dockerfile's own commands, must satisfy Cargo.toml; then the
     copied tree must pass `cargo check --locked --offline`;
  2. the runtime stage. It assembles the stage's file layout in a folder:
     - the binary and /opt/lapack (gathered by scripts/gather-lapack, as
       the build stage does);
     - the dynamic libraries they need, each of which must be one the
       distroless cc base image ships (glibc, libgcc), and nothing else;
     - no shell.
     It then runs the ENTRYPOINT there with chroot, as the stage's USER
     (nonroot, uid 65532), with the stage's ENV, on a read-only root with
     /proc mounted, as a container runtime would give it. Then:
     - /health answers, naming the LAPACK;
     - a 300-DOF modal request is answered with the closed-form
       eigenvalues, and the worker that computed it has /opt/lapack's
       OpenBLAS mapped;
     - the HEALTHCHECK's command exits 0 inside the chroot.
Prints one line per check and "container: N passed, 0 failed"; exits 1 at
the first failure.
"""

import fnmatch
import json
import math
import os
import re
import shlex
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# What gcr.io/distroless/cc-debian12 provides beside an application: glibc
# (libc6) and libgcc (libgcc-s1).
DISTROLESS_CC = {
    "ld-linux-x86-64.so.2", "libc.so.6", "libm.so.6", "libpthread.so.0",
    "libdl.so.2", "librt.so.1", "libgcc_s.so.1",
}
# distroless's nonroot user
NONROOT = 65532

passed = 0


def ok(what):
    global passed
    passed += 1
    print(f"ok: {what}")


def fail(what):
    print(f"FAIL: {what}")
    print(f"container: {passed} passed, 1 failed")
    sys.exit(1)


def check(cond, what):
    ok(what) if cond else fail(what)


def instructions():
    """The Dockerfile's instructions as (stage, keyword, argument text)."""
    text = (ROOT / "Dockerfile").read_text()
    text = re.sub(r"\\\n", " ", text)
    stage, out = -1, []
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        keyword, _, rest = line.partition(" ")
        keyword = keyword.upper()
        if keyword == "FROM":
            stage += 1
        out.append((stage, keyword, rest.strip()))
    return out


def dockerignored(rel):
    patterns = [p.strip() for p in (ROOT / ".dockerignore").read_text().splitlines()
                if p.strip() and not p.startswith("#")]
    return any(rel == p or rel.startswith(p.rstrip("/") + "/") or fnmatch.fnmatch(rel, p)
               for p in patterns)


def copy_context(src, dst):
    """COPY SRC DST from the build context, less .dockerignore."""
    source = ROOT / src
    if source.is_file():
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(source, dst)
        return
    for path in source.rglob("*"):
        rel = path.relative_to(ROOT).as_posix()
        if path.is_file() and not dockerignored(rel):
            target = dst / path.relative_to(source)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(path, target)


def check_build_stage(steps, work):
    build = [(k, a) for s, k, a in steps if s == 0]
    workdir = next(a for k, a in build if k == "WORKDIR")
    ctx = work / "context"
    ctx.mkdir()
    env = dict(os.environ, CARGO_TARGET_DIR=str(ROOT / "target"))
    stubbed = False
    for keyword, arg in build:
        if keyword == "COPY" and not arg.startswith("--"):
            *srcs, dst = shlex.split(arg)
            if dst.startswith("/"):
                continue  # a tool for the build (scripts/gather-lapack)
            for src in srcs:
                target = ctx / dst / Path(src).name if dst.endswith("/") else ctx / dst
                copy_context(src, target)
        elif keyword == "RUN" and "fn main() {}" in arg and not stubbed:
            # the dependency layer: its stub commands, then its build
            stub = arg.split("&& cargo build")[0]
            subprocess.run(["sh", "-c", stub], cwd=ctx, check=True)
            out = subprocess.run(["cargo", "build", "--release", "--locked", "--offline",
                                  "--bin", "__manifest_only__"], cwd=ctx, env=env,
                                 capture_output=True, text=True)
            check("no bin target named" in out.stderr,
                  "the dependency layer's stub sources satisfy Cargo.toml"
                  + ("" if "no bin target named" in out.stderr else f":\n{out.stderr}"))
            for stubs in ("src", "benches"):
                shutil.rmtree(ctx / stubs)
            stubbed = True
    out = subprocess.run(["cargo", "check", "--locked", "--offline", "--bin",
                          "vibration-service"], cwd=ctx, env=env, capture_output=True,
                         text=True)
    check(out.returncode == 0,
          f"the build stage's context ({workdir}: "
          f"{sorted(p.name for p in ctx.iterdir())}) builds"
          + ("" if out.returncode == 0 else f":\n{out.stderr[-3000:]}"))


def needed_libraries(path):
    out = subprocess.run(["ldd", str(path)], capture_output=True, text=True, check=True)
    libs = {}
    for line in out.stdout.splitlines():
        m = re.match(r"\s*(\S+)\s+=>\s+(\S+)", line) or re.match(r"\s*(/\S+)", line)
        if m and m.lastindex == 2:
            libs[m.group(1)] = m.group(2)
        elif m and m.group(1).startswith("/"):
            libs[Path(m.group(1)).name] = m.group(1)
    return libs


def runtime_stage(steps):
    last = max(s for s, _, _ in steps)
    stage = [(k, a) for s, k, a in steps if s == last]
    env = {}
    for k, a in stage:
        if k == "ENV":
            for pair in shlex.split(a):
                key, _, value = pair.partition("=")
                env[key] = value
    copies = [shlex.split(a) for k, a in stage if k == "COPY"]
    user = next(a for k, a in stage if k == "USER")
    entry = json.loads(next(a for k, a in stage if k == "ENTRYPOINT"))
    health = json.loads(next(a for k, a in stage if k == "HEALTHCHECK").split("CMD", 1)[1])
    return env, copies, user, entry, health


def assemble(root, copies, binary, lapack_dir):
    sources = {"/src/target/release/vibration-service": Path(binary),
               "/opt/lapack": Path(lapack_dir)}
    for c in copies:
        check(c[0] == "--from=build" and c[1] in sources,
              f"COPY {' '.join(c)} is a file the check knows how to provide")
        src, dst = sources[c[1]], root / c[2].lstrip("/")
        if src.is_dir():
            shutil.copytree(src, dst)
        else:
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst)
    # the base image's part: the libraries the binary and OpenBLAS need
    needed = needed_libraries(binary)
    for lib in (root / "opt/lapack").iterdir():
        needed.update(needed_libraries(lib))
    shipped = {p.name for p in (root / "opt/lapack").iterdir()}
    base = {name: path for name, path in needed.items()
            if name not in shipped and not name.startswith("linux-vdso")}
    extra = sorted(set(base) - DISTROLESS_CC)
    check(not extra, f"every library needed is in distroless cc or /opt/lapack "
                     f"({sorted(base)}; not there: {extra})")
    for name, path in base.items():
        target = root / path.lstrip("/")
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(os.path.realpath(path), target)
    (root / "lib64").mkdir(exist_ok=True)
    if not (root / "lib64/ld-linux-x86-64.so.2").exists():
        shutil.copy2(os.path.realpath("/lib64/ld-linux-x86-64.so.2"),
                     root / "lib64/ld-linux-x86-64.so.2")
    (root / "etc").mkdir(exist_ok=True)
    (root / "etc/passwd").write_text(
        f"root:x:0:0:root:/root:/sbin/nologin\nnonroot:x:{NONROOT}:{NONROOT}:nonroot:/home/nonroot:/sbin/nologin\n")
    (root / "etc/group").write_text(f"root:x:0:\nnonroot:x:{NONROOT}:\n")
    for d in ("proc", "tmp", "home/nonroot"):
        (root / d).mkdir(parents=True, exist_ok=True)
    files = sorted(p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file())
    check(not any(Path(f).name in ("sh", "bash", "dash", "busybox") for f in files),
          f"the layout has no shell: {files}")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def chain_model(n):
    """n unit masses, fixed at both ends by unit springs."""
    springs = [{"dofs": [0], "stiffness": 1.0}]
    springs += [{"dofs": [i, i + 1], "stiffness": 1.0} for i in range(n - 1)]
    springs.append({"dofs": [n - 1], "stiffness": 1.0})
    return {"masses": [1.0] * n, "springs": springs}


def post(url, body):
    req = urllib.request.Request(url, data=json.dumps(body).encode(),
                                 headers={"content-type": "application/json"})
    with urllib.request.urlopen(req, timeout=60) as r:
        return json.load(r)


def run(root, env, user, entry, health):
    uid = NONROOT if user == "nonroot" else int(user)
    port = free_port()
    env = dict(env, VIBRATION_BIND=f"127.0.0.1:{port}", VIBRATION_WORKERS="1")
    chroot = [shutil.which("chroot") or "/usr/sbin/chroot", f"--userspec={uid}:{uid}", str(root)]
    subprocess.run(["mount", "--bind", str(root), str(root)], check=True)
    subprocess.run(["mount", "-o", "remount,bind,ro", str(root)], check=True)
    subprocess.run(["mount", "-t", "proc", "proc", str(root / "proc")], check=True)
    proc = None
    try:
        probe = subprocess.run(chroot + ["/usr/local/bin/vibration-service", "--version"],
                               env={}, capture_output=True, text=True)
        writable = subprocess.run(["touch", str(root / "tmp/x")], capture_output=True)
        check(writable.returncode != 0, "the root is read-only (readOnlyRootFilesystem)")
        proc = subprocess.Popen(chroot + entry, env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE, text=True)
        deadline = time.time() + 30
        while True:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/health", timeout=2) as r:
                    status = json.load(r)
                break
            except OSError:
                if proc.poll() is not None or time.time() > deadline:
                    fail(f"the entrypoint did not serve in the chroot "
                         f"({probe.stdout}{probe.stderr}): "
                         f"{proc.stderr.read() if proc.poll() is not None else 'timeout'}")
                time.sleep(0.1)
        uids = re.search(r"^Uid:\s+(.*)$", Path(f"/proc/{proc.pid}/status").read_text(), re.M)
        check(uids and set(uids.group(1).split()) == {str(uid)},
              f"the server runs as uid {uid} (real, effective, saved: {uids and uids.group(1)})")
        check(status.get("status") == "ok" and status.get("lapack"),
              f"/health in the chroot as uid {uid}: {status}")
        n = 300
        answer = post(f"http://127.0.0.1:{port}/v1/modal", {"model": chain_model(n)})
        omega = [m["natural_frequency"]["rad_s"] for m in answer["modes"]]
        want = [2 * math.sin(j * math.pi / (2 * (n + 1))) for j in range(1, n + 1)]
        err = max(abs(a - b) / b for a, b in zip(sorted(omega), want))
        check(len(omega) == n and err < 1e-9,
              f"a {n}-DOF modal analysis matches 2 sin(j pi / 2(n+1)) (largest relative error {err:.1e})")
        workers = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True,
                                 text=True).stdout.split()
        maps = "".join(Path(f"/proc/{w}/maps").read_text() for w in workers)
        check("/opt/lapack/libopenblas.so.0" in maps,
              f"its worker ({', '.join(workers)}) has /opt/lapack/libopenblas.so.0 mapped")
        hc = subprocess.run(chroot + health, env=env, capture_output=True, text=True)
        check(hc.returncode == 0, f"HEALTHCHECK {health} exits {hc.returncode} in the chroot")
    finally:
        if proc is not None and proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=40)
            except subprocess.TimeoutExpired:
                proc.kill()
        subprocess.run(["umount", str(root / "proc")], check=False)
        subprocess.run(["umount", str(root)], check=False)


def main():
    binary, lapack_dir = sys.argv[1:]
    if os.geteuid() != 0:
        fail("the container check needs root (chroot, mount)")
    steps = instructions()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        check_build_stage(steps, work)
        env, copies, user, entry, health = runtime_stage(steps)
        root = work / "rootfs"
        root.mkdir()
        assemble(root, copies, binary, lapack_dir)
        run(root, env, user, entry, health)
    print(f"container: {passed} passed, 0 failed")


if __name__ == "__main__":
    main()
