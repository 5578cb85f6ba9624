"""Assemble scripts/strips.sh's renders into one labelled strip (rows: final image,
indirect irradiance at 4x exposure; columns: techniques off, today's default, ground truth)."""
import sys
import numpy as np
import OpenEXR
import Imath
from PIL import Image, ImageDraw

d, scene, out = sys.argv[1:4]


def exr_rgb(path):
    f = OpenEXR.InputFile(path)
    dw = f.header()["dataWindow"]
    w, h = dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1
    pt = Imath.PixelType(Imath.PixelType.FLOAT)
    return np.stack([np.frombuffer(f.channel(c, pt), np.float32).reshape(h, w) for c in "RGB"], -1)


def display(x, exposure, tonemap):
    # bounce::output::Tonemap and composite.frag's tonemap(), then the sRGB curve.
    x = np.maximum(x * exposure, 0.0)
    if tonemap == "reinhard":
        x = x / (1.0 + x)
    elif tonemap == "aces":
        x = (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)
    x = np.clip(x, 0.0, 1.0)
    s = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return Image.fromarray((s * 255.0 + 0.5).astype(np.uint8))


tonemap = "aces" if scene == "cornell-box" else "none"
gt_ind = display(exr_rgb(f"{d}/gt.irradiance.exr"), 4.0, tonemap)
rows = [
    ("final", [f"{d}/before-final.png", f"{d}/after-final.png", f"{d}/gt.png"]),
    ("indirect x4", [f"{d}/before-indirect.png", f"{d}/after-indirect.png", gt_ind]),
]
cols = ["techniques off", "today's default", "ground truth"]
tiles = [[Image.open(p).convert("RGB") if isinstance(p, str) else p for p in r] for _, r in rows]
w, h = tiles[0][0].size
top, left = 18, 78
sheet = Image.new("RGB", (left + 3 * w, top + 2 * h), "white")
g = ImageDraw.Draw(sheet)
for j, c in enumerate(cols):
    g.text((left + j * w + 4, 3), c, fill="black")
for i, (name, _) in enumerate(rows):
    g.text((4, top + i * h + h // 2), name, fill="black")
    for j, t in enumerate(tiles[i]):
        sheet.paste(t, (left + j * w, top + i * h))
sheet.save(out)
print(out)
