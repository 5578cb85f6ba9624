#!/usr/bin/env bash
# What several lights cost: the built-in room and boxes of scenes/room-lamps.toml lit by
# one spot, by three spots (one gather for all three, at the same samples per pixel), by
# one point light and by a spot, a point light and a sun, timed by `bounce bench --speed`
# (the frame with indirect light against the DL+SSAO frame, alternating rounds).
#   bash scripts/light_cost.sh [OUT [WIDTH HEIGHT [SCENES [ROUNDS]]]]
#   (defaults /tmp/light-cost, 512 512, one-spot,three-spots,one-point,spot-point-sun, 3;
#   each scene's round runs every --speed configuration: ~2.5 min per scene and round)
# Time it on a quiet machine (no build or test beside it; quote the load average).
set -euo pipefail
root=$(git rev-parse --show-toplevel)
out=${1:-/tmp/light-cost}; w=${2:-512}; h=${3:-512}
names=${4:-one-spot,three-spots,one-point,spot-point-sun}; rounds=${5:-3}
mkdir -p "$out"
python3 - "$root" "$out" <<'PY'
import sys
root, out = sys.argv[1], sys.argv[2]
base = open(f"{root}/scenes/room-lamps.toml").read()
head = base[:base.index("[[light]]")]
models = base[base.index("[[model]]"):].replace('path = "unit-box.obj"', f'path = "{root}/scenes/unit-box.obj"')
def spot(x, z):
    return (f'[[light]]\ntype = "spot"\nposition = [{x}, 1.9, {z}]\n'
            f'direction = [{-0.8 * x:.2f}, -1.9, {-0.8 * z:.2f}]\ninner = 30.0\nouter = 45.0\nintensity = 3.0\n\n')
point = '[[light]]\ntype = "point"\nposition = [0.55, 1.45, -0.55]\nintensity = 1.0\n\n'
sun = '[[light]]\ntype = "directional"\ndirection = [-0.35, -0.55, -1.0]\nirradiance = 1.5\n\n'
scenes = {
    "one-spot": spot(-0.6, 0.6),
    "three-spots": spot(-0.6, 0.6) + spot(0.6, 0.6) + spot(0.0, -0.6),
    "one-point": point,
    "spot-point-sun": spot(-0.6, 0.6) + point + sun,
}
for name, lights in scenes.items():
    open(f"{out}/{name}.toml", "w").write(head.replace('name = "room-lamps"', f'name = "{name}"') + lights + models)
PY
uptime
"$root/target/release/bounce" bench --speed \
  --scenes "$(echo "$names" | sed "s|\([^,]*\)|$out/\1.toml|g")" \
  --width "$w" --height "$h" --frames 5 --rounds "$rounds" --out "$out"
uptime
