#!/usr/bin/env bash
# Frame-time check for refactors (issue #14: new/old >= 0.97): builds commit BASE beside
# the repository, then renders each scene with the BASE binary and the working tree's,
# alternating old/new in every round, and prints the median frame_wall_ms of each and
# old/new (> 1: the working tree is faster), also as the median of each round's old/new.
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
    for which in old new; do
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
PY
rm -rf "$out"
git -C "$root" worktree remove --force "$wt"
