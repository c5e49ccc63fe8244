#!/usr/bin/env bash
# Results stay put: run a scenario with every controller on every rail (ρ = 1, --no-timing) with
# two builds of `heavyhaul` and compare what they write. metrics.json must agree to 1e-9
# (relative, every number), timeseries.csv and events.csv byte for byte.
#
#   scripts/results-stay-put.sh snapshot DIR [SCENARIO]   # runs the current build into DIR
#   scripts/results-stay-put.sh compare BEFORE AFTER      # compares two snapshot folders
#
# A typical use: `snapshot /tmp/before` on the old commit, `snapshot /tmp/after` on the new one,
# then `compare /tmp/before /tmp/after`. HEAVYHAUL (default target/release/heavyhaul) names the
# binary; STEPS (default: the scenario's duration) shortens the runs.
set -euo pipefail
cd "$(dirname "$0")/.."
cmd=${1:-}
case "$cmd" in
snapshot)
    dir=${2:?snapshot DIR [SCENARIO]}
    scenario=${3:-scenarios/paper.toml}
    bin=${HEAVYHAUL:-target/release/heavyhaul}
    steps=()
    if [ -n "${STEPS:-}" ]; then steps=(--steps "$STEPS"); fi
    mkdir -p "$dir"
    for c in pid mpc tube-mpc rpi-tube-mpc; do
        for r in dry wet snow; do
            "$bin" run "$scenario" --controller "$c" --condition "$r" --rho 1 --no-timing \
                "${steps[@]}" --out "$dir/$c-$r" >/dev/null
        done
    done
    echo "snapshot of $scenario in $dir"
    ;;
compare)
    before=${2:?compare BEFORE AFTER}
    after=${3:?compare BEFORE AFTER}
    python3 - "$before" "$after" <<'EOF'
import json, math, os, sys

before, after = sys.argv[1], sys.argv[2]

def walk(a, b, path, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{path}.{k}: only in {'after' if k in b else 'before'}")
            else:
                walk(a[k], b[k], f"{path}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: length {len(a)} -> {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            walk(x, y, f"{path}[{i}]", out)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        if not math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12):
            out.append(f"{path}: {a} -> {b}")
    elif a != b:
        out.append(f"{path}: {a!r} -> {b!r}")

runs = sorted(d for d in os.listdir(before) if os.path.isdir(os.path.join(before, d)))
if not runs:
    sys.exit(f"no runs in {before}")
bad = 0
for run in runs:
    diffs = []
    ma = json.load(open(os.path.join(before, run, "metrics.json")))
    mb = json.load(open(os.path.join(after, run, "metrics.json")))
    walk(ma, mb, "metrics", diffs)
    for f in ("timeseries.csv", "events.csv"):
        if open(os.path.join(before, run, f), "rb").read() != open(os.path.join(after, run, f), "rb").read():
            diffs.append(f"{f} differs")
    bad += len(diffs)
    print(f"{run}: {'same' if not diffs else str(len(diffs)) + ' differences'}")
    for d in diffs[:10]:
        print("   ", d)
print(f"{len(runs)} runs, {bad} differences")
sys.exit(1 if bad else 0)
EOF
    ;;
*)
    echo "usage: $0 snapshot DIR [SCENARIO] | compare BEFORE AFTER" >&2
    exit 2
    ;;
esac
