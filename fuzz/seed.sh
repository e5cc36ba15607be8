#!/usr/bin/env bash
# Seeds the fuzz corpora (fuzz/corpus/TARGET) from real files made by the
# visroad binary: a configuration for 64x48 cameras, a 24-pair simulated
# dataset (its joints.csv and PNG frames), a model trained on it and two
# short recordings (lz4 and uncompressed). They are made here rather than
# committed: a model and a recording are binary and change with the
# formats. The few hand-made seeds (JPEG streams, which nothing in the
# project writes) are committed under fuzz/seeds/.
#
# Usage: fuzz/seed.sh [VISROAD]   (default: target/debug/visroad)
# Takes a few seconds; leaves nothing outside fuzz/corpus.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
visroad=${1:-$root/target/debug/visroad}
[ -x "$visroad" ] || { echo "seed.sh: no visroad binary at $visroad (cargo build first)" >&2; exit 2; }
corpus=$here/corpus
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

for t in model recording config joints_csv ipc_goal mjpeg png; do
    mkdir -p "$corpus/$t"
done

# A configuration small enough that a model is 50 kB and a frame 3 kB.
cfg=$work/tiny.toml
sed -e 's/^width = 640/width = 64/' -e 's/^height = 480/height = 48/' \
    -e 's/^focal_px = 600.0/focal_px = 60.0/' \
    -e 's/^downscale = \[220, 165\]/downscale = [32, 24]/' \
    -e 's/^projection_dims = \[7175, 7175\]/projection_dims = [128, 128]/' \
    -e 's/^dims = 80 /dims = 4 /' -e 's/^basis_dims = 300/basis_dims = 64/' \
    -e 's/^rank = 300 /rank = 64 /' \
    -e 's/^fps = 30.0/fps = 5.0/' -e 's/^chunk_size_kib = 8192/chunk_size_kib = 64/' \
    "$root/calibration/sim-a465.toml" >"$cfg"
cp "$root/calibration/sim-a465.toml" "$corpus/config/embedded.toml"
cp "$cfg" "$corpus/config/tiny.toml"

"$visroad" --config "$cfg" -q dataset synth --out "$work/ds" --n 24 >/dev/null
cp "$work/ds/joints.csv" "$corpus/joints_csv/joints.csv"
cp "$work/ds/cam0/000000.png" "$corpus/png/cam0-frame.png"
cp "$work/ds/cam1/000005.png" "$corpus/png/cam1-frame.png"
cp "$work/ds/masks/cam0/000000.png" "$corpus/png/mask.png"
cp "$work/ds/background/cam0.png" "$corpus/png/background.png"
cp "$here"/seeds/png/* "$corpus/png/"
cp "$here"/seeds/mjpeg/* "$corpus/mjpeg/"

"$visroad" --config "$cfg" -q train --dataset "$work/ds" --out "$work/m.vrm" >/dev/null
# The model target's first byte: 1 seals (length and CRC fixed up after
# mutation), 0 leaves the bytes as they are.
{ printf '\001'; cat "$work/m.vrm"; } >"$corpus/model/tiny-sealed"
{ printf '\000'; cat "$work/m.vrm"; } >"$corpus/model/tiny"

"$visroad" --config "$cfg" -q record --sim --out "$corpus/recording/lz4.mcap" --duration 0.3 --force >/dev/null
sed -i 's/^compression = "lz4"/compression = "none"/' "$cfg"
"$visroad" --config "$cfg" -q record --sim --out "$corpus/recording/none.mcap" --duration 0.3 --force >/dev/null

# Goal requests as the client builds them (visroad::daemon::client): the
# header's fields little-endian, then the payload; the target's limits are
# 3 joints and 8x6 frames.
python3 - "$corpus/ipc_goal" <<'EOF'
import struct, sys
out = sys.argv[1]
def header(kind, n_joints, goal, images):
    h = struct.pack('<IIQII', 1, kind, 42, n_joints, 0)
    h += struct.pack('<6d', *(goal + [0.0] * (6 - len(goal))))
    for w, ht, fmt, ln in images:
        h += struct.pack('<IIII', w, ht, fmt, ln)
    return h
none = [(0, 0, 0, 0)] * 2
open(f'{out}/joints', 'wb').write(header(2, 3, [10.0, -20.0, 30.0], none))
gray = bytes(range(48))
open(f'{out}/gray', 'wb').write(header(1, 0, [], [(8, 6, 1, 48)] * 2) + gray + gray)
rgb = bytes(i % 256 for i in range(144))
yuyv = bytes(range(96))
open(f'{out}/rgb-yuyv', 'wb').write(header(1, 0, [], [(8, 6, 2, 144), (8, 6, 3, 96)]) + rgb + yuyv)
EOF
du -sh "$corpus"/* | sed "s|$corpus/||"
