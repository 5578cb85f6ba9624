#!/usr/bin/env bash
# Export SCENE to Mitsuba 3, render it there and with `bounce reference groundtruth` (two
# seeds each, box pixel filter), and print the comparison table of
# scripts/mitsuba_reference.py (docs/ground-truth.md, "Render and compare").
#   bash scripts/mitsuba_check.sh SCENE [SIZE [SPP [OUT]]]    (defaults 128, 512, /tmp/gtcmp)
# Needs a Python with mitsuba and numpy in $PY (default /work/venv-mi/bin/python; see
# docs/ground-truth.md) and Debian's libllvm19 for the llvm_ad_rgb variant.
set -euo pipefail
scene=${1:?usage: mitsuba_check.sh SCENE [SIZE [SPP [OUT]]]}
size=${2:-128}; spp=${3:-512}; out=${4:-/tmp/gtcmp}
py=${PY:-/work/venv-mi/bin/python}
root=$(git rev-parse --show-toplevel)
cd "$root"
cargo build --release --quiet
b=target/release/bounce
name=$(basename "$scene" .toml)
mkdir -p "$out"
$b export-mitsuba "$scene" --out "$out/mi-$name" --width "$size" --height "$size"
"$py" scripts/mitsuba_reference.py render "$out/mi-$name" --spp "$spp"
for s in 1 2; do
  $b reference groundtruth --scene "$scene" --width "$size" --height "$size" \
      --spp "$spp" --seed "$s" --pixel-filter box --exr "$out/gt-$name-s$s.exr"
done
"$py" scripts/mitsuba_reference.py compare "$out/mi-$name/mi" \
    "$out/gt-$name-s1.exr" "$out/gt-$name-s2.exr"
