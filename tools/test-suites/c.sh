#!/usr/bin/env bash
# The C interface's suite (crates/impmap-c): builds the library with cargo, packages it with
# CMake (the build-folder package and an installed one under target/c-test/prefix), then builds
# the C11 and C++17 tests against those packages with -Wall -Wextra -Werror and runs them through
# ctest: once under AddressSanitizer and UndefinedBehaviorSanitizer (against the installed
# package), once without (against the build-folder package; the allocation count, which needs
# the real malloc, and the benchmark's build). Installs cmake and a C/C++ compiler with apt-get
# when they are missing. Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$PWD
out="$root/target/c-test"

if ! command -v cmake >/dev/null || ! command -v g++ >/dev/null; then
  if [[ "$(id -u)" == 0 ]]; then
    apt-get update
    DEBIAN_FRONTEND=noninteractive apt-get install -y cmake g++
  else
    sudo apt-get update
    sudo DEBIAN_FRONTEND=noninteractive apt-get install -y cmake g++
  fi
fi

# The library, the Rust reference loop the ros2_control-shaped test compares with, and the
# command-line tool the kinematics and mappings are compared with. One build of the whole
# workspace, so that its features are unified as in `cargo test --workspace` and nothing that
# command built is rebuilt here (building `-p impmap-c` and `-p impmap-app` apart would each
# resolve other features of the shared dependencies, and rebuild them).
cargo build --release --quiet --workspace --lib --bins --example reference_loop
target_dir="$(cargo metadata --format-version 1 --no-deps | sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p')"
release="$target_dir/release"

rm -rf "$out"
mkdir -p "$out"
cmake -S crates/impmap-c -B "$out/package" -DIMPMAP_LIBRARY_DIR="$release" >"$out/package.log"
cmake --install "$out/package" --prefix "$out/prefix" >>"$out/package.log"

jobs="$(nproc 2>/dev/null || echo 2)"
common=(-DIMPMAP_REPO_ROOT="$root" -DIMPMAP_BIN="$release/impmap"
  -DIMPMAP_REFERENCE_LOOP="$release/examples/reference_loop")

echo "== C/C++ tests under AddressSanitizer and UndefinedBehaviorSanitizer (installed package)"
cmake -S crates/impmap-c/cxx -B "$out/sanitized" -DIMPMAP_SANITIZE=ON -DCMAKE_PREFIX_PATH="$out/prefix" \
  "${common[@]}" >"$out/sanitized.log"
cmake --build "$out/sanitized" -j "$jobs" >>"$out/sanitized.log"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir "$out/sanitized" --output-on-failure

echo "== C/C++ tests without sanitizers (build-folder package): allocation count, shared library"
cmake -S crates/impmap-c/cxx -B "$out/plain" -DIMPMAP_SANITIZE=OFF -Dimpmap_DIR="$out/package" \
  "${common[@]}" >"$out/plain.log"
cmake --build "$out/plain" -j "$jobs" >>"$out/plain.log"
ctest --test-dir "$out/plain" --output-on-failure
