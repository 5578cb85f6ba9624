#!/usr/bin/env bash
# The README's picture (docs/readme-default.png): the built-in scene at 256², the final
# image, the ambient occlusion and the indirect irradiance (×1.5), side by side.
# Usage: bash scripts/readme_image.sh   (needs: pip install pillow)
set -euo pipefail
root=$(git rev-parse --show-toplevel)
b="$root/target/release/bounce"
[ -x "$b" ] || (cd "$root" && cargo build --release -q)
d=$(mktemp -d)
"$b" render --width 256 --height 256 --out "$d/final.png" >/dev/null 2>&1
"$b" render --width 256 --height 256 --view ao --out "$d/ao.png" >/dev/null 2>&1
"$b" render --width 256 --height 256 --view indirect --exposure 1.5 --out "$d/indirect.png" >/dev/null 2>&1
python3 - "$d" "$root/docs/readme-default.png" <<'PY'
import sys
from PIL import Image
d, out = sys.argv[1], sys.argv[2]
tiles = [Image.open(f"{d}/{n}.png").convert("RGB") for n in ("final", "ao", "indirect")]
w, h = tiles[0].size
gap = 4
strip = Image.new("RGB", (3 * w + 2 * gap, h), (255, 255, 255))
for i, t in enumerate(tiles):
    strip.paste(t, (i * (w + gap), 0))
strip.save(out)
print(f"wrote {out}")
PY
rm -rf "$d"
