#!/usr/bin/env python3
"""Mitsuba 3 reference for a scene written by `bounce export-mitsuba`, and its comparison
with `bounce reference groundtruth` (docs/ground-truth.md).

Mitsuba is not a dependency of bounce: install it outside the repository, e.g.
    python3 -m venv /work/venv-mi && /work/venv-mi/bin/pip install mitsuba numpy
(the llvm_* variants need Debian's libllvm19; scalar_rgb needs nothing).

render: two independent halves (seeds S and S+1), each rendered at max_depth 2 (direct)
and 3 (direct + one diffuse bounce) with the same seed, so that full - direct is exactly
the one-bounce part of the same paths (the direct noise cancels; it is >= 0 everywhere).
Writes, for PREFIX (default DIR/mi):
    PREFIX.direct.exr, PREFIX.indirect.exr (= full - direct), PREFIX.final.exr
    PREFIX.mask.geometry.exr  pixel centre hits geometry (as bounce's G-buffer)
    PREFIX.mask.interior.exr  the 3x3 pixel block around it, sampled 4x4 per pixel,
                              sees one shape, normals within 20 deg, depth within 10 %
    PREFIX.noise.json         noise of the mean image: RMS((A-B)/2) / RMS((A+B)/2)
                              on geometry / interior pixels, per quantity
compare: rel RMSE (RMSE / RMS of the Mitsuba image, all channels) and mean ratio
(mean bounce / mean Mitsuba) of gt.exr, gt.direct.exr, gt.indirect.exr against the
Mitsuba images, on both masks, next to the noise of both references.

    python3 scripts/mitsuba_reference.py render /tmp/mi-default --spp 4096
    bounce reference groundtruth --width 256 --height 256 --spp 8192 \
        --pixel-filter box --exr gt.exr > gt.log
    python3 scripts/mitsuba_reference.py compare /tmp/mi-default/mi gt.exr --gt-log gt.log
"""

import argparse
import json
import math
import os
import sys
import time


def load_mitsuba(variant, threads):
    import mitsuba as mi

    try:
        mi.set_variant(variant)
    except Exception as e:  # a missing variant or a missing libLLVM
        sys.exit(f"error: cannot use Mitsuba variant {variant!r}: {e}")
    if threads and variant.startswith("llvm"):
        import drjit as dr

        dr.set_thread_count(threads)
    return mi


def rel_noise(a, b, mask):
    """RMS((A-B)/2) / RMS((A+B)/2) over the masked pixels (all channels)."""
    import numpy as np

    m = mask.astype(bool)
    if not m.any():
        return float("nan")
    half = (a - b)[m] / 2
    mean = (a + b)[m] / 2
    rms = float(np.sqrt(np.mean(mean**2)))
    return float(np.sqrt(np.mean(half**2))) / rms if rms > 0 else float("nan")


def masks(mi, scene, sub=4, normal_deg=20.0, depth_rel=0.10):
    """(geometry, interior) boolean masks of shape (H, W); see the module docstring."""
    import drjit as dr
    import numpy as np

    sensor = scene.sensors()[0]
    w, h = sensor.film().crop_size()

    def cast(fx, fy):
        ray, _ = sensor.sample_ray(
            0.0, 0.0, mi.Point2f(mi.Float(fx), mi.Float(fy)), mi.Point2f(0.5, 0.5)
        )
        si = scene.ray_intersect(ray)
        hit = np.array(si.is_valid())
        t = np.where(hit, np.array(si.t), 0.0)
        n = np.stack([np.array(si.n[i]) for i in range(3)], axis=-1)
        sid = np.array(dr.reinterpret_array(mi.UInt32, si.shape))
        return hit, t, n, sid

    ys, xs = np.mgrid[0:h, 0:w]
    hit_c, t_c, n_c, id_c = cast(((xs + 0.5) / w).ravel(), ((ys + 0.5) / h).ravel())
    geometry = hit_c.reshape(h, w)
    t_c, n_c, id_c = t_c.reshape(h, w), n_c.reshape(h, w, 3), id_c.reshape(h, w)

    # Sub-samples: (h*sub, w*sub) grid.
    sy, sx = np.mgrid[0 : h * sub, 0 : w * sub]
    hit_s, t_s, n_s, id_s = cast(
        ((sx + 0.5) / (w * sub)).ravel(), ((sy + 0.5) / (h * sub)).ravel()
    )
    hit_s = hit_s.reshape(h * sub, w * sub)
    t_s = t_s.reshape(h * sub, w * sub)
    n_s = n_s.reshape(h * sub, w * sub, 3)
    id_s = id_s.reshape(h * sub, w * sub)

    # Per pixel: does every sub-sample agree with the pixel centre?
    cos_max = math.cos(math.radians(normal_deg))
    rep = lambda a: np.repeat(np.repeat(a, sub, axis=0), sub, axis=1)  # noqa: E731
    ok_s = (
        hit_s
        & (id_s == rep(id_c))
        & (np.einsum("ijk,ijk->ij", n_s, rep(n_c)) > cos_max)
        & (np.abs(t_s - rep(t_c)) <= depth_rel * rep(t_c))
        & rep(geometry)
    )
    ok_px = ok_s.reshape(h, sub, w, sub).all(axis=(1, 3))
    # ... and so do the 8 neighbours' samples, compared with this pixel's centre.
    interior = np.zeros((h, w), dtype=bool)
    inner = np.ones((h - 2, w - 2), dtype=bool) & ok_px[1:-1, 1:-1]
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            yy = slice(1 + dy, h - 1 + dy)
            xx = slice(1 + dx, w - 1 + dx)
            # The neighbour's samples against the centre pixel's surface.
            nb = np.ones((h - 2, w - 2), dtype=bool)
            for j in range(sub):
                for i in range(sub):
                    s_hit = hit_s[j::sub, i::sub][yy, xx]
                    s_id = id_s[j::sub, i::sub][yy, xx]
                    s_n = n_s[j::sub, i::sub][yy, xx]
                    s_t = t_s[j::sub, i::sub][yy, xx]
                    c_id, c_n, c_t = id_c[1:-1, 1:-1], n_c[1:-1, 1:-1], t_c[1:-1, 1:-1]
                    nb &= (
                        s_hit
                        & (s_id == c_id)
                        & (np.einsum("ijk,ijk->ij", s_n, c_n) > cos_max)
                        & (np.abs(s_t - c_t) <= 2 * depth_rel * c_t)
                    )
            inner &= nb
    interior[1:-1, 1:-1] = inner
    return geometry, interior


def write_exr(mi, path, img):
    import numpy as np

    mi.Bitmap(np.ascontiguousarray(img, dtype=np.float32)).write(path)


def cmd_render(a):
    import numpy as np

    mi = load_mitsuba(a.variant, a.threads)
    xml = os.path.join(a.scene_dir, "scene.xml")
    if not os.path.isfile(xml):
        sys.exit(f"error: {xml} does not exist (write it with `bounce export-mitsuba`)")
    if a.spp < 1:
        sys.exit("error: --spp must be at least 1")
    prefix = a.out or os.path.join(a.scene_dir, "mi")
    params = {}
    if a.width:
        params["resx"] = a.width
    if a.height:
        params["resy"] = a.height
    scenes = {d: mi.load_file(xml, max_depth=d, **params) for d in (2, 3)}
    imgs = {}
    t0 = time.time()
    for half in (0, 1):
        for d in (2, 3):
            t = time.time()
            img = np.array(mi.render(scenes[d], spp=a.spp, seed=a.seed + half))
            imgs[(d, half)] = img[..., :3].astype(np.float64)
            print(
                f"half {half} max_depth {d}: {a.spp} spp in {time.time() - t:.1f} s",
                flush=True,
            )
    total = time.time() - t0
    direct = [imgs[(2, h)] for h in (0, 1)]
    full = [imgs[(3, h)] for h in (0, 1)]
    indirect = [f - d for f, d in zip(full, direct)]
    neg = min(float(i.min()) for i in indirect)
    # The masks cast a million rays at once: they need a JIT (llvm/cuda) variant.
    if not a.variant.startswith(("llvm", "cuda")):
        mi = load_mitsuba(a.mask_variant, a.threads)
    geometry, interior = masks(mi, mi.load_file(xml, **params))
    out = {
        "scene_dir": os.path.abspath(a.scene_dir),
        "variant": a.variant,
        "spp_per_half": a.spp,
        "halves": 2,
        "seeds": [a.seed, a.seed + 1],
        "seconds": round(total, 1),
        "min_indirect": neg,
        "geometry_pixels": int(geometry.sum()),
        "interior_pixels": int(interior.sum()),
        "noise": {},
    }
    for name, pair in (("direct", direct), ("indirect", indirect), ("final", full)):
        mean = (pair[0] + pair[1]) / 2
        write_exr(mi, f"{prefix}.{name}.exr", mean)
        out["noise"][name] = {
            "geometry": rel_noise(pair[0], pair[1], geometry),
            "interior": rel_noise(pair[0], pair[1], interior),
        }
    for name, m in (("geometry", geometry), ("interior", interior)):
        write_exr(mi, f"{prefix}.mask.{name}.exr", np.repeat(m[..., None], 3, axis=2))
    with open(f"{prefix}.noise.json", "w") as f:
        json.dump(out, f, indent=2)
    print(
        f"{a.variant}, 2 x {a.spp} spp, {total:.0f} s; {out['geometry_pixels']} geometry / "
        f"{out['interior_pixels']} interior pixels; min(full - direct) = {neg:.3g}"
    )
    for name, n in out["noise"].items():
        print(
            f"noise of {prefix}.{name}.exr: {100 * n['geometry']:.2f} % (geometry), "
            f"{100 * n['interior']:.2f} % (interior)"
        )


def read_exr(path):
    import numpy as np
    import mitsuba as mi

    if not os.path.isfile(path):
        sys.exit(f"error: {path} does not exist")
    return np.array(mi.Bitmap(path).convert(mi.Bitmap.PixelFormat.RGB,
                                            mi.Struct.Type.Float32, False)).astype(np.float64)


def cmd_compare(a):
    import numpy as np

    load_mitsuba("scalar_rgb", 0)
    with open(f"{a.prefix}.noise.json") as f:
        mi_noise = json.load(f)["noise"]
    gt_noise = {}
    if a.gt_log:
        # The line `bounce reference groundtruth` prints: "noise (...): final 0.0188,
        # direct 0.0031, indirect 0.0765, irradiance 0.0800".
        with open(a.gt_log) as f:
            line = next((l for l in f if l.startswith("noise (")), None)
        if line is None:
            sys.exit(f"error: {a.gt_log} has no 'noise (...)' line of reference groundtruth")
        for part in line.split(":", 1)[1].split(","):
            k, v = part.split()
            gt_noise[k] = float(v)
    for part in filter(None, (a.gt_noise or "").split(",")):
        k, _, v = part.partition("=")
        gt_noise[k.strip()] = float(v)
    def gt_files(path):
        base = path[:-4] if path.endswith(".exr") else path
        return {"final": path, "direct": f"{base}.direct.exr", "indirect": f"{base}.indirect.exr"}

    if len(a.gt) > 2:
        sys.exit("error: give one gt.exr, or two from runs with different --seed")
    mks = {k: read_exr(f"{a.prefix}.mask.{k}.exr")[..., 0] > 0.5 for k in ("geometry", "interior")}
    rows = []
    for q in ("direct", "indirect", "final"):
        m_img = read_exr(f"{a.prefix}.{q}.exr")
        g_runs = []
        for path in a.gt:
            f = gt_files(path)[q]
            g = read_exr(f)
            if m_img.shape != g.shape:
                sys.exit(f"error: {f} is {g.shape[1]}x{g.shape[0]}, "
                         f"the Mitsuba image {m_img.shape[1]}x{m_img.shape[0]}")
            g_runs.append(g)
        g_img = sum(g_runs) / len(g_runs)
        for mk, m in mks.items():
            d, r = g_img[m], m_img[m]
            rms = float(np.sqrt(np.mean(r**2)))
            rel = float(np.sqrt(np.mean((d - r) ** 2))) / rms
            ratio = float(d.mean() / r.mean())
            n_mi = mi_noise[q][mk]
            # Two runs: bounce's noise on this very mask, from their difference (the
            # noise of their mean); one run: the figure it printed (geometry pixels).
            n_gt = rel_noise(*g_runs, m) if len(g_runs) == 2 else gt_noise.get(q)
            comb = math.sqrt(n_mi**2 + n_gt**2) if n_gt is not None else float("nan")
            # Without bias, rel RMSE² ≈ noise_mi² + noise_gt²; what is left over bounds
            # the systematic difference.
            excess = math.sqrt(max(0.0, rel**2 - comb**2)) if n_gt is not None else float("nan")
            rows.append(dict(quantity=q, mask=mk, pixels=int(m.sum()), rel_rmse=rel,
                             mean_ratio=ratio, noise_mitsuba=n_mi, noise_bounce=n_gt,
                             combined_noise=comb, excess=excess))
    print("| quantity | pixels | rel RMSE | mean ratio bounce/Mitsuba | noise Mitsuba | "
          "noise bounce | combined noise | sqrt(RMSE² − noise²) | within |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---|")
    for r in rows:
        nb = "?" if r["noise_bounce"] is None else f"{100 * r['noise_bounce']:.2f} %"
        # "Within" allows 10 % for the uncertainty of the two-half noise estimates.
        within = "?" if math.isnan(r["combined_noise"]) else (
            "yes" if r["rel_rmse"] <= 1.1 * r["combined_noise"] else "NO")
        print(f"| {r['quantity']} | {r['mask']} ({r['pixels']}) | {100 * r['rel_rmse']:.2f} % | "
              f"{r['mean_ratio']:.4f} | {100 * r['noise_mitsuba']:.2f} % | {nb} | "
              f"{100 * r['combined_noise']:.2f} % | {100 * r['excess']:.2f} % | {within} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=2)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("render", help="render the Mitsuba reference of an exported scene")
    r.add_argument("scene_dir", help="folder written by `bounce export-mitsuba`")
    r.add_argument("--spp", type=int, default=1024, help="samples per pixel per half")
    r.add_argument("--seed", type=int, default=1)
    r.add_argument("--variant", default="llvm_ad_rgb", help="e.g. llvm_ad_rgb, scalar_rgb")
    r.add_argument("--mask-variant", default="llvm_ad_rgb",
                   help="JIT variant for the masks when --variant is a scalar one")
    r.add_argument("--threads", type=int, default=0, help="LLVM worker threads (0: all)")
    r.add_argument("--width", type=int, default=0, help="override the film width")
    r.add_argument("--height", type=int, default=0, help="override the film height")
    r.add_argument("--out", help="output prefix (default SCENE_DIR/mi)")
    r.set_defaults(func=cmd_render)
    c = sub.add_parser("compare", help="compare bounce's groundtruth EXRs with Mitsuba's")
    c.add_argument("prefix", help="the prefix `render` wrote (e.g. /tmp/mi-default/mi)")
    c.add_argument("gt", nargs="+", help="gt.exr of `bounce reference groundtruth` "
                   "(.direct/.indirect beside); two runs with different --seed give bounce's "
                   "noise on each mask and are averaged")
    c.add_argument("--gt-noise", help="bounce's noise, e.g. final=0.004,direct=0.002,indirect=0.015")
    c.add_argument("--gt-log", help="a file with the stdout of reference groundtruth "
                   "(its 'noise (...)' line gives bounce's noise)")
    c.add_argument("--json", help="write the rows as JSON")
    c.set_defaults(func=cmd_compare)
    a = p.parse_args()
    a.func(a)


if __name__ == "__main__":
    main()
