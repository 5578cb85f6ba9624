#!/usr/bin/env bash
# Does `bounce view --target-ms T` land within 10 % of T? For each budget, a windowed run
# of the default scene (no vsync) writes a trace at frame FRAMES; the median GPU frame
# time of the trace's last 24 frames is compared with T, beside the controller's own
# lines (its steps and its settle).
#   bash scripts/target_ms_check.sh [BUDGETS [WIDTH HEIGHT [FRAMES]]]
#   (defaults "700 900 1600", 1280 720, 130; needs python3, and Xvfb when DISPLAY is unset;
#   on lavapipe at 1280x720 one run takes 2-4 minutes)
# Time it on a quiet machine (no build or test beside it; quote the load average).
set -euo pipefail
root=$(git rev-parse --show-toplevel)
budgets=${1:-700 900 1600}; w=${2:-1280}; h=${3:-720}; frames=${4:-130}
bounce=${BOUNCE:-$root/target/release/bounce}
out=$(mktemp -d)
if [ -z "${DISPLAY:-}" ]; then
    Xvfb :78 -screen 0 "$((w + 64))x$((h + 64))x24" -nolisten tcp >/dev/null 2>&1 &
    xvfb=$!
    trap 'kill $xvfb' EXIT
    export DISPLAY=:78
    sleep 1
fi
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
for t in $budgets; do
    printf 'frame %d trace %s/t%s.json\nframe %d quit\n' "$frames" "$out" "$t" "$((frames + 1))" \
        > "$out/script-$t.txt"
    "$bounce" view --width "$w" --height "$h" --no-vsync --target-ms "$t" \
        --script "$out/script-$t.txt" > "$out/out-$t.txt" 2>&1
    grep '^target-ms' "$out/out-$t.txt" || true
    python3 - "$out/t$t.json" "$t" <<'PY'
import collections, json, statistics, sys
events = json.load(open(sys.argv[1]))["traceEvents"]
target = float(sys.argv[2])
frames = collections.defaultdict(float)
for e in events:
    if e.get("ph") == "X" and e.get("cat") == "gpu":
        frames[e["args"]["frame"]] += e["args"]["ms"]
last = [frames[k] for k in sorted(frames)[-24:]]
m = statistics.median(last)
print(f"T = {target:.0f} ms: last 24 frames median {m:.1f} ms ({100 * (m / target - 1):+.1f} %), "
      f"min {min(last):.0f}, max {max(last):.0f}")
PY
done
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
