#!/usr/bin/env bash
# The demo behind `make demo`: the whole loop on the embedded simulator.
# Synthesize a labelled dataset, train a model, start the daemon in sim mode
# (the simulated CRS controller on a pseudo-terminal, paced at the baud
# rate, and the simulator's cameras rendering its true joint state), send
# goal image pairs rendered at known configurations over iceoryx2, and print
# per goal the estimated vs true goal angles, the path and the final error.
# Exits non-zero, saying why, when any goal is not reached or the daemon
# does not stop cleanly. A goal the daemon's goal gate refuses (Uncertain,
# Unseen, Ambiguous) is no failure when the estimate it refused was more
# than 2° off the true goal: refusing it is the job. One refused with a
# good estimate is a failure, and so is every goal refused.
# Usage: scripts/demo.sh VISROAD_BINARY OUT_DIR N_PAIRS
set -euo pipefail
bin=${1:?visroad binary}
out=${2:?output folder}
n=${3:-600}
reducer=pca
# Goals: midway between consecutive samples of the synthesized sequence, so
# inside what the model has seen but never a training configuration.
goal_rows=(101 251 401 521)
started=$(date +%s)
mkdir -p "$out"
# A domain of its own, so the demo never talks to another daemon.
cfg="$out/visroad.toml"
root=$(cd "$(dirname "$0")/.." && pwd)
prefix="visroad_demo_$$_"
# The demo shows planning and control on the studio scene, whose silhouettes
# are exact; the lab scene (the default) is for the vision tests and figures.
sed -e "s/^ipc_prefix = [^#]*/ipc_prefix = \"$prefix\" /" -e 's/^scene = "lab"/scene = "studio"/' \
    "$root/calibration/sim-a465.toml" > "$cfg"

echo "== 1. synthesize a labelled dataset: $n frame pairs, sequence mode"
"$bin" --config "$cfg" dataset synth --out "$out/dataset" --n "$n" --mode sequence --force

echo "== 2. train: front end over the dataset as video, reducer $reducer, GP regression, roadmap"
"$bin" --config "$cfg" train --dataset "$out/dataset" --reducer "$reducer" --out "$out/model.vrm"

echo "== 3. start the daemon in sim mode (log: $out/daemon.log)"
"$bin" --config "$cfg" daemon --sim --model "$out/model.vrm" > "$out/daemon.log" 2>&1 &
daemon=$!
trap 'kill "$daemon" 2>/dev/null || true' EXIT
for _ in $(seq 100); do
    grep -q "daemon running" "$out/daemon.log" && break
    kill -0 "$daemon" 2>/dev/null || { cat "$out/daemon.log"; exit 1; }
    sleep 0.1
done

# Goals are refused until the cameras stream: wait for the first estimate.
"$bin" -q --config "$cfg" watch --count 1 > /dev/null
echo "== 4. send goal image pairs rendered at known configurations"
goals=()
for r in "${goal_rows[@]}"; do
    goals+=("$(awk -F, -v r="$r" 'NR == r + 1 { for (i = 2; i <= NF; i++) a[i] = $i }
        NR == r + 2 { s = ""; for (i = 2; i <= NF; i++) s = s sprintf("%s%.3f", (i > 2 ? "," : ""), (a[i] + $i) / 2); print s }' \
        "$out/dataset/joints.csv")")
done
field() { sed -n "s/.*\"$1\":\[\([^]]*\)\].*/\1/p" | tail -n 1; }
failed=()
refused=()
# A refusal by the goal gate counts as right when the refused estimate was
# off by more than this on a joint (the daemon's goal tolerance is 2°).
refuse_below_deg=2.0
printf '\n%-24s %-24s %-18s %4s %-24s %8s\n' "true goal (deg)" "estimated (deg)" "± σ (deg)" "wps" "arm at Done (deg)" "max err"
for g in "${goals[@]}"; do
    dir="$out/goal_${g//,/_}"
    "$bin" -q --config "$cfg" sim render --joints "$g" --out "$dir" > /dev/null
    if ! "$bin" -q --config "$cfg" goal --images "$dir/cam0.png" "$dir/cam1.png" --wait --json > "$dir/responses.jsonl" 2> "$dir/goal.err"; then
        reason=$(tail -n 1 "$dir/responses.jsonl" | sed -n 's/.*"event":"Rejected".*"reason":"\([A-Za-z]*\)".*/\1/p')
        case "$reason" in Uncertain | Unseen | Ambiguous)
            # The goal gate refused what the cameras cannot tell apart: right
            # only if the estimate it refused was off (we know the truth).
            "$bin" -q --config "$cfg" estimate --model "$out/model.vrm" --images "$dir/cam0.png" "$dir/cam1.png" --json > "$dir/estimate.json"
            off=$(awk -v a="$(field angles_deg < "$dir/estimate.json")" -v b="$g" 'BEGIN { n = split(a, x, ","); split(b, y, ","); m = 0;
                for (i = 1; i <= n; i++) { d = x[i] - y[i]; if (d < 0) d = -d; if (d > m) m = d } printf "%.2f", m }')
            if awk -v e="$off" -v lim="$refuse_below_deg" 'BEGIN { exit !(e > lim) }'; then
                printf '%-24s REFUSED (%s), rightly: the estimate was %s° off\n' "$g" "$reason" "$off"
                refused+=("$g")
                continue
            fi
            why="refused as $reason though the estimate was only $off° off"
            ;;
        *) why="$(tail -n 1 "$dir/responses.jsonl") $(tail -n 1 "$dir/goal.err")" ;;
        esac
        printf '%-24s NOT REACHED: %s\n' "$g" "$why"
        failed+=("goal $g: $why")
        continue
    fi
    est=$(grep '"Accepted"' "$dir/responses.jsonl" | field goal_deg)
    sig=$(grep '"Accepted"' "$dir/responses.jsonl" | field goal_sigma_deg)
    wps=$(grep '"Accepted"' "$dir/responses.jsonl" | sed -n 's/.*"waypoints_total":\([0-9]*\).*/\1/p')
    at=$(grep '"Done"' "$dir/responses.jsonl" | field position_deg)
    err=$(awk -v a="$at" -v b="$g" 'BEGIN { n = split(a, x, ","); split(b, y, ","); m = 0;
        for (i = 1; i <= n; i++) { d = x[i] - y[i]; if (d < 0) d = -d; if (d > m) m = d } printf "%.2f", m }')
    fmt() { awk -v v="$1" 'BEGIN { n = split(v, x, ","); s = ""; for (i = 1; i <= n; i++) s = s sprintf("%s%.2f", (i > 1 ? "," : ""), x[i]); print s }'; }
    printf '%-24s %-24s %-18s %4s %-24s %8s\n' "$g" "$(fmt "$est")" "$(fmt "$sig")" "$wps" "$(fmt "$at")" "$err"
done
echo
echo "paths (roadmap nodes per plan, from the daemon's log):"
grep "goal accepted" "$out/daemon.log" | sed 's/^.*goal accepted/ /; s/ goal=.*//' || true

kill -TERM "$daemon"
stopped=0
wait "$daemon" || stopped=$?
trap - EXIT
if [ "$stopped" -ne 0 ]; then
    failed+=("the daemon exited with status $stopped (log: $out/daemon.log): $(grep -E 'giving up|ERROR' "$out/daemon.log" | tail -n 1 || true)")
fi
elapsed=$(( $(date +%s) - started ))
echo
if [ "${#failed[@]}" -gt 0 ]; then
    echo "demo FAILED after ${elapsed} s: ${#failed[@]} problem(s) of ${#goals[@]} goals:" >&2
    printf '  %s\n' "${failed[@]}" >&2
    exit 1
fi
reached=$(( ${#goals[@]} - ${#refused[@]} ))
if [ "$reached" -eq 0 ]; then
    echo "demo FAILED after ${elapsed} s: every goal was refused" >&2
    exit 1
fi
summary="all ${#goals[@]} goals reached"
[ "${#refused[@]}" -gt 0 ] && summary="$reached of ${#goals[@]} goals reached, ${#refused[@]} rightly refused (the estimate off by more than ${refuse_below_deg}°)"
echo "demo done in ${elapsed} s ($n pairs, reducer $reducer): $summary; dataset $out/dataset, model $out/model.vrm, daemon log $out/daemon.log"
