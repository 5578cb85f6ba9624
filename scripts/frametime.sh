#!/usr/bin/env bash
# Frame-time check for refactors (new/old >= 0.97): builds commit BASE beside
# the repository, then renders each scene with the BASE binary and the working tree's,
# alternating old/new in every round (and which goes first), and prints the median
# frame_wall_ms of each and old/new (> 1: the working tree is faster), also as the median
# of each round's old/new, and per pass the median of each round's GPU-time ratio.
#   bash scripts/frametime.sh [BASE] [ROUNDS] [SCENE...]   (defaults: HEAD~1, 5, default bunny)
set -euo pipefail
base=${1:-HEAD~1}
rounds=${2:-5}
shift 2 || shift $#
scenes=("$@")
[ ${#scenes[@]} -gt 0 ] || scenes=(default bunny)
root=$(git rev-parse --show-toplevel)
rev=$(git -C "$root" rev-parse --short "$base")
wt=$(dirname "$root")/.bounce-frametime-$rev
[ -d "$wt" ] || git -C "$root" worktree add --detach "$wt" "$base" >/dev/null
# Its own target directory (kept: the dependencies build once).
base_target=$root/target/frametime-base
(cd "$wt" && CARGO_TARGET_DIR=$base_target cargo build --release -q)
(cd "$root" && cargo build --release -q)
out=$(mktemp -d)
for round in $(seq "$rounds"); do
  for scene in "${scenes[@]}"; do
    # Old first in odd rounds, new first in even ones (no order bias).
    order="old new"; [ $((round % 2)) -eq 0 ] && order="new old"
    for which in $order; do
      bin=$root/target/release/bounce; [ $which = old ] && bin=$base_target/release/bounce
      (cd "$root" && "$bin" render --scene "$scene" --frames 12 \
         --no-light-cache --width 256 --height 256 --stats "$out/$which-$scene-$round.json" \
         --out "$out/img.png" >"$out/log" 2>&1) || { cat "$out/log"; exit 1; }
    done
  done
done
python3 - "$out" "$rounds" "${scenes[@]}" <<'PY'
import json, statistics, sys
out, rounds, scenes = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
for s in scenes:
    m = {w: [json.load(open(f"{out}/{w}-{s}-{r}.json"))["frame_wall_ms"] for r in range(1, rounds + 1)]
         for w in ("old", "new")}
    o, n = statistics.median(m["old"]), statistics.median(m["new"])
    # Each round runs old then new back to back: the median of the rounds' own ratios is
    # robust to the machine's load drifting between rounds.
    paired = statistics.median(a / b for a, b in zip(m["old"], m["new"]))
    print(f"{s:10} old {o:8.1f} ms  new {n:8.1f} ms  old/new {o / n:.3f}  paired {paired:.3f}  "
          f"(old {min(m['old']):.1f}-{max(m['old']):.1f}, new {min(m['new']):.1f}-{max(m['new']):.1f})")
    # Per pass: the median of each round's old/new GPU time (where to look if it moved).
    per = {w: [json.load(open(f"{out}/{w}-{s}-{r}.json"))["passes_ms"] for r in range(1, rounds + 1)]
           for w in ("old", "new")}
    names = [k for k in per["new"][0] if all(k in d for d in per["old"] + per["new"])]
    cells = []
    for k in names:
        r = statistics.median(a[k] / b[k] for a, b in zip(per["old"], per["new"]) if b[k] > 0)
        cells.append(f"{k} {statistics.median(d[k] for d in per['new']):.1f} ms {r:.2f}")
    print(f"{'':10} per pass (new median, paired old/new): " + ", ".join(cells))
PY
rm -rf "$out"
git -C "$root" worktree remove --force "$wt"
