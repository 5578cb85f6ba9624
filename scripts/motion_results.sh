#!/usr/bin/env bash
# Regenerates the figures of docs/results.md's "In motion" section: `bounce bench --path`
# on default, room-side and bunny, for today's default, --accumulate 16 (with its temporal
# gradient and history fill), --accumulate 16 without them and the thesis'
# configurations, along an orbit, a light sweep and a light jump. The per-frame truths are
# cached under target/bounce-cache, so a second run only renders.
#   bash scripts/motion_results.sh [OUT_DIR]   (default target/motion-results)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/motion-results}
assets=${ASSETS:-../shared/assets}
cargo build --release --quiet
for path in orbit:30 light-sweep:30 light-jump:4:90; do
    name=${path%%:*}
    ./target/release/bounce bench --scenes default,room-side,bunny --assets "$assets" \
        --path "$path" --frames 16 --width 128 --height 128 --gt-spp 512 \
        --out "$out/$name" > /dev/null
done
for name in orbit light-sweep light-jump; do cat "$out/$name/motion.md"; echo; done
