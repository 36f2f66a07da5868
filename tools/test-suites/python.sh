#!/usr/bin/env bash
# The Python package's suite: builds crates/impmap-py into a virtual environment under target/
# and runs its pytest tests against the impmap binary of the same checkout.
#
# Needs only the Rust toolchain and Python >= 3.10 with pip and venv ($PYTHON, default python3).
# First run: creates target/py-venv, installs crates/impmap-py/requirements-test.txt (pinned)
# and builds everything; later runs reinstall only when the requirements change and rebuild
# incrementally. The package is built in its own target folder (target/py-build), because
# maturin builds PyO3 for an extension module, and sharing target/release with `cargo test`
# would rebuild PyO3 on every switch. Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$PWD
venv="$root/target/py-venv"
req="$root/crates/impmap-py/requirements-test.txt"

if [ ! -x "$venv/bin/python" ]; then
  "${PYTHON:-python3}" -m venv "$venv"
fi
stamp="$venv/.requirements.sha256"
want=$(sha256sum "$req" | cut -d' ' -f1)
if [ "$(cat "$stamp" 2>/dev/null || true)" != "$want" ]; then
  "$venv/bin/python" -m pip install --quiet --upgrade pip
  "$venv/bin/python" -m pip install --quiet -r "$req"
  echo "$want" > "$stamp"
fi

# The binary the tests compare with (a no-op when `cargo test --workspace --release` built it).
cargo build --release --quiet -p impmap-app --bin impmap

# The README's install command, without build isolation (maturin is already in the venv).
PATH="$venv/bin:$PATH" CARGO_TARGET_DIR="$root/target/py-build" \
  "$venv/bin/python" -m pip install --quiet --no-build-isolation --force-reinstall --no-deps \
  "$root/crates/impmap-py"

cd "$root/crates/impmap-py"
IMPMAP_BIN="$root/target/release/impmap" IMPMAP_REQUIRE_BIN=1 \
  "$venv/bin/python" -m pytest -q -p no:cacheprovider tests
