#!/usr/bin/env bash
# The formation table: every controller on every rail (ρ = 1, --no-timing) on one scenario, with
# the gap-plan deviation, stalls, the trip ratio, the planned opening and the violations from
# each run's metrics.json (docs/formats.md). Used for the before/after tables of planning work.
#
#   scripts/formation-table.sh SCENARIO [DIR]   # DIR keeps the runs (default: a temporary folder)
#
# HEAVYHAUL (default target/release/heavyhaul) names the binary; STEPS shortens the runs.
set -euo pipefail
cd "$(dirname "$0")/.."
scenario=${1:?formation-table.sh SCENARIO [DIR]}
dir=${2:-$(mktemp -d)}
bin=${HEAVYHAUL:-target/release/heavyhaul}
steps=()
if [ -n "${STEPS:-}" ]; then steps=(--steps "$STEPS"); fi
for c in pid mpc tube-mpc rpi-tube-mpc; do
    for r in dry wet snow; do
        "$bin" run "$scenario" --controller "$c" --condition "$r" --rho 1 --no-timing \
            "${steps[@]}" --out "$dir/$c-$r" >/dev/null 2>&1 &
    done
    wait
done
python3 - "$dir" "$scenario" <<'EOF'
import json, os, sys

d, scenario = sys.argv[1], sys.argv[2]
print(f"{scenario}  (runs in {d})")
head = ("run", "max dev m", "mean dev m", "lost", "stalled", "trip ratio", "opening m",
        "safety", "limit", "fallbacks")
print("| " + " | ".join(head) + " |")
print("|" + "---|" * len(head))
for c in ("pid", "mpc", "tube-mpc", "rpi-tube-mpc"):
    for r in ("dry", "wet", "snow"):
        m = json.load(open(os.path.join(d, f"{c}-{r}", "metrics.json")))
        cells = (f"{c} {r}", f"{m['max_gap_plan_deviation_m']:.1f}",
                 f"{m['mean_gap_plan_deviation_m']:.1f}", m["formation_lost_steps"],
                 m["counters"]["stalled_steps"], f"{m['trip']['min_distance_ratio']:.4f}",
                 f"{m['mean_gap_opening_m']:.0f}", m["safety_violations"],
                 m["speed_limit_violations"], m["solver_fallbacks"])
        print("| " + " | ".join(str(x) for x in cells) + " |")
EOF
