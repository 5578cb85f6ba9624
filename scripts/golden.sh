#!/usr/bin/env bash
# Golden check for refactors: renders every scene in scenes/ and the default × every --view
# (+ two final-image configurations) at commit BASE and in the working tree, and fails
# unless every image is bit-identical (tests/golden/main.rs; in older commits
# tests/golden.rs, the same test).
#   bash scripts/golden.sh [BASE]     (BASE defaults to HEAD; ~1 min a side in release on
#                                      2 cores, plus building BASE)
set -euo pipefail
base=${1:-HEAD}
root=$(git rev-parse --show-toplevel)
rev=$(git -C "$root" rev-parse --short "$base")
out=$root/target/golden; mkdir -p "$out"
# Beside the repository, so that ../shared/assets resolves as it does here.
wt=$(dirname "$root")/.bounce-golden-$rev
if [ ! -f "$out/$rev.txt" ]; then
  [ -d "$wt" ] || git -C "$root" worktree add --detach "$wt" "$base" >/dev/null
  # --include-ignored: older commits mark the test #[ignore] instead of `test = false`.
  (cd "$wt" && CARGO_TARGET_DIR=$root/target BOUNCE_GOLDEN_WRITE=$out/$rev.txt \
     cargo test --release --test golden -- --include-ignored --nocapture)
  git -C "$root" worktree remove --force "$wt"
fi
cd "$root" && BOUNCE_GOLDEN_CHECK=$out/$rev.txt \
  cargo test --release --test golden -- --include-ignored --nocapture
