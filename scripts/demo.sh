#!/usr/bin/env bash
# The demo behind `make demo`: the main job on the embedded simulator, as far
# as the program goes today: synthesize a labelled dataset, train a model,
# estimate a goal pair rendered at known angles, and drive the simulated CRS
# controller (on a pseudo-terminal, paced at the baud rate) to those angles.
# Usage: scripts/demo.sh VISROAD_BINARY OUT_DIR N_PAIRS
set -euo pipefail
bin=${1:?visroad binary}
out=${2:?output folder}
n=${3:-600}
reducer=pca
goal=20,-10,-30
started=$(date +%s)
mkdir -p "$out"

echo "== 1. synthesize a labelled dataset: $n frame pairs, sequence mode (embedded sim-a465 config)"
"$bin" dataset synth --out "$out/dataset" --n "$n" --mode sequence --force

echo "== 2. train: front end over the dataset as video, reducer $reducer, GP regression"
"$bin" train --dataset "$out/dataset" --reducer "$reducer" --out "$out/model.vrm"

echo "== 3. render a goal pair at joints $goal (waist, shoulder, elbow) and estimate it"
"$bin" sim render --joints "$goal" --out "$out/goal"
"$bin" estimate --model "$out/model.vrm" --images "$out/goal/cam0.png" "$out/goal/cam1.png"

echo "== 4. the simulated CRS controller on a pty (started homed): move to the goal, read the position back"
"$bin" -q sim controller --homed > "$out/controller.out" 2>&1 &
controller=$!
trap 'kill "$controller" 2>/dev/null || true' EXIT
for _ in $(seq 50); do [ -s "$out/controller.out" ] && break; sleep 0.1; done
port=$(head -n 1 "$out/controller.out")
"$bin" arm --port "$port" move --joints "$goal"
"$bin" arm --port "$port" where
kill "$controller" 2>/dev/null || true

elapsed=$(( $(date +%s) - started ))
echo
echo "demo done in ${elapsed} s ($n pairs, reducer $reducer):"
echo "  dataset  $out/dataset    (cam0/, cam1/, masks/, background/, joints.csv)"
echo "  model    $out/model.vrm"
echo "  goal     $out/goal       (cam0.png cam1.png mask0.png mask1.png)"
echo "  the arm was driven over the simulated controller at $port"
