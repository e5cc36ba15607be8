#!/usr/bin/env bash
# The demo behind `make demo`: the main job on the embedded simulator.
# Usage: scripts/demo.sh VISROAD_BINARY OUT_DIR N_PAIRS
set -euo pipefail
bin=${1:?visroad binary}
out=${2:?output folder}
n=${3:-600}
started=$(date +%s)
mkdir -p "$out"

echo "== 1. synthesize a labelled dataset: $n frame pairs, sequence mode (embedded sim-a465 config)"
"$bin" dataset synth --out "$out/dataset" --n "$n" --mode sequence --force

echo "== 2. render one frame pair at joints 30,20,-40 (waist, shoulder, elbow)"
"$bin" sim render --joints 30,20,-40 --out "$out/render"

elapsed=$(( $(date +%s) - started ))
echo
echo "demo done in ${elapsed} s:"
echo "  dataset  $out/dataset  (cam0/, cam1/, masks/, background/, joints.csv)"
echo "  render   $out/render   (cam0.png cam1.png mask0.png mask1.png)"
