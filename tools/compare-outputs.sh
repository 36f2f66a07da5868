#!/usr/bin/env bash
# Compares the outputs of two revisions of impmap: every CSV byte for byte (a file whose
# columns were only reordered is reported as such, matched by name), and every number of every
# summary.json (keys present in both; renamed keys are listed, not compared).
#
#   tools/compare-outputs.sh BASE [HEAD]      # revisions; HEAD defaults to the working tree
#
# It builds each revision in a temporary worktree (release profile, one target folder per
# side, so a build of one revision can never stand in for the other),
# runs `paper`, `experiment` and `replay scenarios/example-push.csv` (ldmm and cic, ideal and
# scenario plant) into a folder per revision, and diffs them. Timing keys
# (`*seconds*`) and provenance keys are skipped. Exit code 0 when identical.
set -euo pipefail
top=$(git rev-parse --show-toplevel)
base=${1:?usage: tools/compare-outputs.sh BASE [HEAD]}
head=${2:-}
work=$(mktemp -d)
trap 'git -C "$top" worktree remove --force "$work/base-src" >/dev/null 2>&1 || true; [ -z "$head" ] || git -C "$top" worktree remove --force "$work/head-src" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
target_root="${CARGO_TARGET_DIR:-$top/target}/compare"

build_and_run() { # src out side
  local src=$1 out=$2 side=$3
  local target="$target_root-$side"
  (cd "$src" && CARGO_TARGET_DIR="$target" cargo build --release -q -p impmap-app)
  local bin="$target/release/impmap"
  mkdir -p "$out"
  (cd "$src" &&
    "$bin" paper --out "$out/paper" >/dev/null &&
    "$bin" experiment --out "$out/experiment" >/dev/null &&
    "$bin" replay scenarios/example-push.csv --out "$out/replay-ldmm" >/dev/null &&
    "$bin" replay scenarios/example-push.csv --method cic --out "$out/replay-cic" >/dev/null &&
    "$bin" replay scenarios/example-push.csv --plant scenario --out "$out/replay-plant" >/dev/null)
}

git -C "$top" worktree add --detach "$work/base-src" "$base" >/dev/null
build_and_run "$work/base-src" "$work/base" base
if [ -n "$head" ]; then
  git -C "$top" worktree add --detach "$work/head-src" "$head" >/dev/null
  build_and_run "$work/head-src" "$work/head" head
else
  build_and_run "$top" "$work/head" head
fi

status=0
while IFS= read -r f; do
  rel=${f#"$work/base/"}
  if cmp -s "$f" "$work/head/$rel"; then
    continue
  fi
  # Not byte-identical: the same columns (matched by name) with the same cells is a reorder of
  # the schema, reported but not a difference of numbers.
  if python3 - "$f" "$work/head/$rel" <<'PY'
import csv, sys
def table(path):
    with open(path, newline="") as fh:
        rows = [r for r in csv.reader(fh) if r and not r[0].startswith("#")]
    return rows[0], {name: [r[i] for r in rows[1:]] for i, name in enumerate(rows[0])}
(hb, b), (hh, h) = table(sys.argv[1]), table(sys.argv[2])
sys.exit(0 if b == h else 1)
PY
  then
    echo "CSV columns reordered, every value identical: $rel"
  else
    echo "CSV differs: $rel"
    status=1
  fi
done < <(find "$work/base" -name '*.csv' | sort)

python3 - "$work/base" "$work/head" <<'PY' || status=1
import json, pathlib, sys
base, head = map(pathlib.Path, sys.argv[1:3])
bad = 0
def walk(a, b, path):
    global bad
    if isinstance(a, dict) and isinstance(b, dict):
        for k in a:
            if "seconds" in k or k in ("provenance", "impmap_version", "git_commit", "date"):
                continue
            if k in b:
                walk(a[k], b[k], f"{path}.{k}")
            else:
                print(f"key only in BASE (renamed or removed): {path}.{k}")
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            walk(x, y, f"{path}[{i}]")
    elif a != b:
        print(f"differs: {path}: {a!r} != {b!r}")
        bad += 1
for f in sorted(base.rglob("summary.json")):
    rel = f.relative_to(base)
    walk(json.loads(f.read_text()), json.loads((head / rel).read_text()), str(rel))
sys.exit(1 if bad else 0)
PY
[ $status = 0 ] && echo "outputs identical (CSV bytes, summary numbers)"
exit $status
