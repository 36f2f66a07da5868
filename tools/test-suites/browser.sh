#!/usr/bin/env bash
# The explorer in a real browser (issue 11): builds the page (tools/build-explorer), serves it
# with `impmap explore` on a free port of 127.0.0.1, and runs the Playwright tests in
# web/tests/ against Debian's Chromium. Installs what it needs on first use: the wasm target and
# wasm-bindgen-cli (through tools/build-explorer), Debian's chromium (apt-get) and the pinned
# playwright-core (npm ci; no browser download). Screenshots, the downloaded scenario, its
# command-line run and the update timings go to target/browser-test/ (CI artefacts).
set -euo pipefail
cd "$(dirname "$0")/../.."
root="$PWD"
out="$root/target/browser-test"

chromium="${CHROMIUM:-/usr/bin/chromium}"
if [[ ! -x "$chromium" ]]; then
  if [[ "$(id -u)" == 0 ]]; then
    apt-get update
    DEBIAN_FRONTEND=noninteractive apt-get install -y chromium
  else
    sudo apt-get update
    sudo DEBIAN_FRONTEND=noninteractive apt-get install -y chromium
  fi
fi

(cd web/tests && npm ci --no-audit --no-fund)

tools/build-explorer target/explorer
cargo build --release -p impmap-app
target_dir="$(cargo metadata --format-version 1 --no-deps | sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p')"
bin="$target_dir/release/impmap"

rm -rf "$out"
mkdir -p "$out"
"$bin" explore --dir target/explorer --port 0 >"$out/server.log" 2>&1 &
server=$!
trap 'kill "$server" 2>/dev/null || true; wait "$server" 2>/dev/null || true' EXIT
url=""
for _ in $(seq 1 100); do
  url="$(grep -o 'http://127\.0\.0\.1:[0-9]*/' "$out/server.log" || true)"
  [[ -n "$url" ]] && break
  if ! kill -0 "$server" 2>/dev/null; then
    cat "$out/server.log" >&2
    echo "impmap explore did not start" >&2
    exit 1
  fi
  sleep 0.1
done
[[ -n "$url" ]] || { echo "impmap explore printed no address" >&2; exit 1; }
echo "explorer at $url"

cd web/tests
EXPLORER_URL="$url" IMPMAP_BIN="$bin" OUT_DIR="$out" CHROMIUM="$chromium" node --test --test-concurrency=1 explorer.test.mjs
