"""The techniques' tables from a `bounce bench` CSV (scripts/strips.sh's companion): per
scene, today's default ("base"), the renderer with the techniques beyond the thesis off
("techniques-off") and every technique
switched off one at a time, with frame time and error against the path-traced ground
truth; then the goals and the Pareto comparison (does some row beat every techniques-off row at
no more frame time?). Usage: python3 scripts/technique_table.py bench.csv"""
import csv
import sys
from collections import defaultdict

rows = list(csv.DictReader(open(sys.argv[1])))
by_scene = defaultdict(list)
for r in rows:
    by_scene[(r["scene"], r["width"], r["height"])].append(r)

ORDER = ["base", "techniques-off", "thesis-200", "visibility=off", "visibility=rsm",
         "visibility-steps=2", "visibility-steps=4", "rotate=off", "rotate=on",
         "denoise=off", "interp-test=distance", "interp-test=plane", "albedo=unorm",
         "albedo=f16", "ao-on=all", "wide-spot=single", "fallback=gather",
         "blur-kernel=2d", "rsm-samples=50", "rsm-samples=100", "rsm-samples=150",
         "rsm-samples=400", "techniques-off rsm-samples=400"]
ROOM = {"default", "room-side", "bunny", "buddha", "car"}


def f(r, k, d=3):
    v = r.get(k, "")
    return "–" if v in ("", "nan") else f"{float(v):.{d}f}"


def pct(r, k):
    v = r.get(k, "")
    return "–" if v in ("", "nan") else f"{100 * float(v):.1f} %"


print("| scene | row | GPU ms | wall ms | indirect rel RMSE (interior) | final rel RMSE | final FLIP | fallback px |")
print("|---|---|---:|---:|---:|---:|---:|---:|")
for (scene, w, h), rs in by_scene.items():
    named = {r["config"]: r for r in rs}
    first = True
    for name in ORDER:
        r = named.get(name)
        if r is None:
            continue
        label = f"**{name}**" if name in ("base", "techniques-off") else name
        print(f"| {scene + f' {w}×{h}' if first else ''} | {label} | {f(r, 'frame_ms', 1)} | {f(r, 'frame_wall_ms', 1)} | "
              f"{pct(r, 'gt_indirect_rel_rmse')} ({pct(r, 'gt_indirect_rel_rmse_interior')}) | "
              f"{pct(r, 'gt_final_rel_rmse')} | {f(r, 'gt_final_flip', 4)} | {pct(r, 'fallback_fraction')} |")
        first = False
print()
print("| scene | time: base / techniques-off (GPU median, fastest round, wall) | indirect rel RMSE: techniques-off → base (goal) | final FLIP: techniques-off → base (goal) | techniques-off rows beaten at ≤ their time (FLIP; indirect) |")
print("|---|---:|---:|---:|---:|")
for (scene, w, h), rs in by_scene.items():
    named = {r["config"]: r for r in rs}
    b, o = named.get("base"), named.get("techniques-off")
    if not (b and o):
        continue
    room = scene in ROOM
    gi, gf = ("10 %", "0.05") if room else ("20 %", "0.10")
    old = [r for r in rs if r["config"].startswith("techniques-off")]
    new = [r for r in rs if not r["config"].startswith("techniques-off")]

    def beaten(key):
        n = 0
        for r in old:
            t = float(r["frame_ms"])
            if any(float(x["frame_ms"]) <= t and float(x[key]) < float(r[key]) for x in new):
                n += 1
        return f"{n}/{len(old)}"

    print(f"| {scene} {w}×{h} | {float(b['frame_ms']) / float(o['frame_ms']):.3f}, "
          f"{float(b['time_min_ms']) / float(o['time_min_ms']):.3f}, "
          f"{float(b['frame_wall_ms']) / float(o['frame_wall_ms']):.3f} | "
          f"{pct(o, 'gt_indirect_rel_rmse')} → {pct(b, 'gt_indirect_rel_rmse')} (≤ {gi}) | "
          f"{f(o, 'gt_final_flip', 4)} → {f(b, 'gt_final_flip', 4)} (≤ {gf}) | "
          f"{beaten('gt_final_flip')}; {beaten('gt_indirect_rel_rmse')} |")

# Each technique's cost and effect across the scenes: the row with it switched against the
# base (time ratio row / base, indirect rel RMSE and final FLIP of the row), one column per
# scene.
scenes = list(by_scene.keys())
print()
print("| row (vs base) | " + " | ".join(f"{s} {w}×{h}" for s, w, h in scenes) + " |")
print("|---|" + "---:|" * len(scenes))
for name in ORDER:
    cells = []
    for key in scenes:
        named = {r["config"]: r for r in by_scene[key]}
        r, b = named.get(name), named.get("base")
        if r is None or b is None:
            cells.append("–")
            continue
        t = float(r["frame_ms"]) / float(b["frame_ms"])
        cells.append(f"{t:.2f}× · {pct(r, 'gt_indirect_rel_rmse')} · {f(r, 'gt_final_flip', 3)}")
    if any(c != "–" for c in cells):
        print(f"| {name} | " + " | ".join(cells) + " |")
