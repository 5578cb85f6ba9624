#!/usr/bin/env bash
# Before/after image strips of the techniques beyond the thesis (docs/strip-<scene>.png):
# the renderer with them off (the `techniques-off` bench row), today's defaults, and the
# path-traced ground truth; the final image and the indirect irradiance at 4x exposure.
# Usage: bash scripts/strips.sh SCENE [SIZE] [SPP]   (needs: pip install numpy OpenEXR pillow)
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:?scene}; size=${2:-256}; spp=${3:-1024}
b=./target/release/bounce
d=target/strips/$scene; mkdir -p "$d"
before=(--visibility off --rotate false --denoise false --interp-test distance --albedo unorm
        --ao-on all --wide-spot single --fallback gather --ssao-blur-kernel 2d --ssao-res full)
common=(--scene "$scene" --width "$size" --height "$size" --frames 1)
$b render "${common[@]}" "${before[@]}" --out "$d/before-final.png" >/dev/null
$b render "${common[@]}" "${before[@]}" --view indirect --exposure 4 --out "$d/before-indirect.png" >/dev/null
$b render "${common[@]}" --out "$d/after-final.png" >/dev/null
$b render "${common[@]}" --view indirect --exposure 4 --out "$d/after-indirect.png" >/dev/null
[ -f "$d/gt.irradiance.exr" ] || $b reference groundtruth --scene "$scene" --width "$size" \
    --height "$size" --spp "$spp" --exr "$d/gt.exr" >/dev/null
python3 scripts/strips.py "$d" "$scene" "docs/strip-$scene.png"
