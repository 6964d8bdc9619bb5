#!/usr/bin/env bash
# Every test of the project, installing what it needs on a fresh machine:
#   1. cargo test (unit and HTTP integration tests)
#   2. the playground in headless Chromium (Debian's chromium, playwright-core)
#   3. schemathesis against the release binary
# Prints "ci: N passed, 0 failed" at the end; any failure stops it non-zero.
set -euo pipefail
cd "$(dirname "$0")/.."
started=$(date +%s)
log() { printf '\n=== %s (%ss)\n' "$*" "$(($(date +%s) - started))"; }
mkdir -p target

log "cargo test"
cargo test 2>&1 | tee target/test.log
passed=$(grep -Eo 'test result: ok\. [0-9]+ passed' target/test.log | awk '{s += $4} END {print s + 0}')

log "browser test (playground)"
if ! command -v chromium >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi
if [ ! -d tests/browser/node_modules/playwright-core ]; then
    PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --prefix tests/browser --no-audit --no-fund
fi
(cd tests/browser && VIBRATION_BIN="$PWD/../../target/debug/vibration-service" \
    node --test --test-reporter=tap) 2>&1 | tee target/browser-test.log
grep -q '^# fail 0$' target/browser-test.log
browser=$(awk '/^# pass /{print $3}' target/browser-test.log)
passed=$((passed + browser))
echo "screenshot: target/browser/playground.png"

log "release build"
cargo build --release

log "schemathesis"
venv=target/ci-venv
if [ ! -x "$venv/bin/schemathesis" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check 'schemathesis==4.32.5'
fi
port=18089
./target/release/vibration-service --bind "127.0.0.1:$port" --log warn &
server=$!
trap 'kill "$server" 2>/dev/null || true' EXIT
for _ in $(seq 1 100); do
    ./target/release/vibration-service healthcheck --bind "127.0.0.1:$port" && break
    sleep 0.1
done
"$venv/bin/schemathesis" --no-color --config-file .ci/schemathesis.toml run \
    "http://127.0.0.1:$port/openapi.json" --checks all --max-examples 200 \
    --request-timeout 30 2>&1 | tee target/schemathesis.log
kill "$server"
wait "$server" 2>/dev/null || true
trap - EXIT

log "done in $(($(date +%s) - started)) s"
echo "ci: ${passed} passed, 0 failed"
