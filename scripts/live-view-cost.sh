#!/usr/bin/env bash
# What the live view costs `daemon --sim`: per topic rate and bandwidth with
# one client on every channel, estimates per second with a client on
# /estimate only (no image is encoded then) against one on every channel,
# and the CPU of the daemon's threads while a client watches everything.
#
# Usage: scripts/live-view-cost.sh MODEL [SECONDS]
# (MODEL: e.g. demo-out/model.vrm from `make demo`). Needs the release
# binary and the subscribe example:
#   cargo build --release --bin visroad
#   cargo build --release -p visroad-live --example subscribe
set -euo pipefail
model=${1:?usage: scripts/live-view-cost.sh MODEL [SECONDS]}
secs=${2:-20}
bin=target/release/visroad
sub=target/release/examples/subscribe
addr=127.0.0.1:8765
log=$(mktemp)
"$bin" daemon --sim --model "$model" --live "$addr" >"$log" 2>&1 &
pid=$!
trap 'kill -TERM $pid 2>/dev/null || true; rm -f "$log"' EXIT
for _ in $(seq 1 100); do grep -q "live view:" "$log" && break; sleep 0.3; done
grep -q "live view:" "$log" || { cat "$log"; exit 1; }
sleep 5
# Per thread name: CPU ticks so far.
threads() {
    for t in /proc/$pid/task/*; do
        echo "$(cat "$t/comm") $(awk '{print $14+$15}' "$t/stat")"
    done | awk '{a[$1]+=$2} END {for (k in a) print k, a[k]}' | sort
}
for round in 1 2; do
    echo "== round $round: a client on /estimate only"
    "$sub" "ws://$addr" "$secs" /estimate | grep "^/estimate"
    echo "== round $round: a client on every channel"
    before=$(mktemp) after=$(mktemp)
    threads >"$before"
    "$sub" "ws://$addr" "$secs" &
    client=$!
    sleep "$(echo "$secs - 1" | bc)"
    threads >"$after"
    wait $client
    echo "thread CPU (cores) over $((secs - 1)) s:"
    join -a2 -e 0 -o 0,1.2,2.2 "$before" "$after" | awk -v s="$((secs - 1))" -v hz="$(getconf CLK_TCK)" \
        '{d = $3 - $2; if (d > 0) printf "  %-12s %.3f\n", $1, d / hz / s}'
    rm -f "$before" "$after"
done
