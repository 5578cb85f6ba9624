// Temporal reuse of the visibility reservoirs (beyond the thesis; --reservoir-history H,
// with --visibility-samples K and --accumulate): included by the low-res gather
// (indirect_gather.comp) after indirect_common.glsl, in its KEPT_RESERVOIRS variants
// (shaders::for_lowres_gather).
//
// Each frame's K reservoirs (indirect_resample.glsl) see that frame's candidates only.
// Written as resampled importance sampling (Talbot et al. 2005), reservoir k keeps sample
// y with W = S / p^(y): p^(y) the target (r + g + b of the sample's unshadowed Eq. 1
// irradiance f(y) at this receiver, without the pattern's weight) and S = P, the sum of
// the candidates' weighted p (so f(y) V(y) W = (P) V g / p, the estimate resample_end
// sums). This file keeps each low-res sample's reservoirs from frame to frame, as
// ReSTIR's temporal reuse does (Bitterli et al. 2020, Alg. 4; Ouyang et al. 2021):
// - The receiver x is reprojected with the previous camera; the nearest low-res sample of
//   the previous frame's grid (its offsets moved with the frame: lowres_offset_of) is
//   reused when the pixel it shaded saw this surface (the history's geometry: plane,
//   distance and normal tests as the accumulation's, shared.h TEMPORAL_*, on the scale of
//   a low-res spacing).
// - Its reservoir k (sample y', W', frames M') becomes one more candidate of reservoir k,
//   of weight p^_now(y') W' M', with M' capped at H - 1: y' is re-evaluated at this
//   receiver against this frame's RSM (the same texel), so a moved light re-weights it.
// - S becomes (P + p^_now(y') W' M') / (1 + M'): the mean total over the frames.
// Not unbiased: the reused sample was drawn for another receiver (where p^_now is 0, its
// frames still count in M: the 1/M weights' bias, darker where the receivers differ), the
// previous frame's RSM may have been another light's, and the near field (summed exactly
// every frame) is outside the reservoirs. Its bias is measured against the every-sample
// gather (tests/suite/reservoirs.rs; docs/results.md).
//
// Storage: per low-res sample and reservoir one uvec2 (8 bytes, K per sample; two halves,
// this frame's written, the last frame's read): x = the kept texel (x | y << 13 | layer << 26;
// RESERVOIR_NONE: nothing kept), y = W as bfloat16 (the high 16 bits of its fp32, rounded
// to nearest even) << 16 | M. Numerical guards:
// - bfloat16 keeps fp32's range (W = S / p^ spans 1e-8 .. 1e8 on the shipped scenes, past
//   fp16's 6e-8 .. 65504) at a relative error <= 2^-9 per frame;
// - a W that is not finite and positive, or above RESERVOIR_W_MAX (where rounding could
//   reach Inf), keeps nothing (RESERVOIR_NONE, M = 0): no NaN or Inf is ever reused;
// - a reused candidate whose weight is not finite and positive is not drawn.
// Provoked by reservoirs::receivers_without_light_get_zero_not_nan (every p is 0).

#define RESERVOIR_W_MAX 1e30

// (kept_reservoirs and hgeom: declared by indirect_gather.comp in every variant.)
#include "history_geometry.glsl"

float resample_frames;

uint reservoir_slot(uint half_index, ivec2 q, ivec2 low, uint k) {
    uint cells = uint(low.x * low.y);
    uint cell = uint(q.y * low.x + q.x);
    return (half_index * cells + cell) * resample_tests + k;
}

// The reservoirs, K, for the loops below: read at a run-time index (frame.glsl's
// frame_zero), so that lavapipe neither inlines the uniform nor unrolls the loops over K
// (unrolled, the reuse's code made the gather's cold compile pass the 60 s fence timeout).
uint kept_count() {
    return min(frame.resample[frame_zero()], uint(MAX_VISIBILITY_SAMPLES));
}

uint reservoir_history() {
    // (read at a run-time index: frame.glsl's frame_zero)
    return min(frame.resample[frame_zero() + 1], uint(MAX_RESERVOIR_HISTORY));
}

// The previous frame's low-res sample for the receiver x (normal n, `footprint` = one
// pixel's size there) of low-res sample grid `low` (scale pixels per sample, `size` pixels):
// false where there is none or it shaded another surface.
bool reservoir_previous(vec3 x, vec3 n, float footprint, ivec2 low, int scale, ivec2 size,
                        out ivec2 qp, out vec3 hp, out vec3 hn) {
    qp = ivec2(0);
    hp = vec3(0.0);
    hn = vec3(0.0, 0.0, 1.0);
    if (frame.temporal.z == 0u || frame.temporal.x == 0u) return false;
    vec4 c = prev_view_proj() * vec4(x, 1.0);
    // Guard: a point behind (or at) the previous camera has no previous pixel.
    if (!(c.w > 0.0)) return false;
    vec2 uv = c.xy / c.w * 0.5 + 0.5;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, vec2(1.0)))) return false;
    ivec2 pixel = ivec2(uv * vec2(size));
    ivec2 off = lowres_offset_of(frame.temporal.x - 1u, scale);
    qp = clamp(ivec2(floor(vec2(pixel - off) / float(scale) + 0.5)), ivec2(0), low - 1);
    if (!history_geometry(min(qp * scale + off, size - 1), size, hp, hn)) return false;
    float spacing = footprint * float(scale);
    vec3 d = hp - x;
    return abs(dot(d, n)) <= TEMPORAL_PLANE_TOL * spacing &&
           dot(d, d) <= (TEMPORAL_DIST_TOL * spacing) * (TEMPORAL_DIST_TOL * spacing) &&
           dot(hn, n) >= TEMPORAL_NORMAL_COS;
}

// Reservoir k's sample of the previous frame, re-evaluated at x: its unshadowed f (0 for a
// texel rsm_texel refuses and for a near one, which near_field sums).
vec3 reservoir_sample(vec3 x, vec3 n, ivec3 texel, out vec3 xp) {
    RsmTexel t;
    xp = vec3(0.0);
    ivec2 centre = near_centre(x, texel.z);
    if (!rsm_texel(x, texel, t) || is_near(texel, centre, x, t.np, t.d, t.dd, t.flux.a))
        return vec3(0.0);
    xp = t.xp;
    return vpl_point(n, t.np, t.flux, t.d, t.dd);
}

// After the candidates (gather_samples), before resample_end: the previous frame's
// reservoirs of this receiver join this frame's.
void reservoir_reuse(vec3 x, vec3 n, float footprint, ivec2 q, ivec2 low, int scale,
                     ivec2 size) {
    resample_frames = 1.0;
    uint h = reservoir_history();
    if (resample_tests == 0u || h < 2u) return;
    ivec2 qp;
    vec3 hp, hn;
    if (!reservoir_previous(x, n, footprint, low, scale, size, qp, hp, hn)) return;
    uint last = (frame.temporal.x + 1u) & 1u;
    // M' of the previous frame (every reservoir of a sample has the same), capped.
    float m = float(min(kept_reservoirs[reservoir_slot(last, qp, low, 0u)].y & 0xffffu, h - 1u));
    if (!(m > 0.0)) return;
    resample_reused = true;
    resample_frames = 1.0 + m;
    uint count = kept_count();
    for (uint k = 0u; k < count; ++k) {
        uvec2 r = kept_reservoirs[reservoir_slot(last, qp, low, k)];
        float total = resample_total;
        bool reused = false;
        if (r.x != RESERVOIR_NONE) {
            ivec3 texel = ivec3(r.x & 0x1fffu, (r.x >> 13u) & 0x1fffu, r.x >> 26u);
            vec3 xp;
            vec3 f = reservoir_sample(x, n, texel, xp);
            float w = (f.r + f.g + f.b) * uintBitsToFloat(r.y & 0xffff0000u) * m;
            if (w > 0.0 && !isinf(w)) {
                total += w;
                resample_state = resample_state * 747796405u + 2891336453u;
                float u = float(pcg_hash(resample_state) >> 8u) * (1.0 / 16777216.0);
                if (u * total < w) {
                    resample_g[k] = f;
                    resample_xp[k] = xp;
                    resample_light[k] = layer_light(texel.z);
                    resample_texel[k] = texel;
                    resample_weight[k] = 1.0;
                    reused = true;
                }
            }
        }
        // The frames whose receiver could have drawn the kept sample (ReSTIR's unbiased
        // normalization, Bitterli et al. 2020 Alg. 6): this frame's always (the reused
        // sample has light here), the previous frames' only where the kept sample has light
        // at the previous receiver (hp, hn) too.
        float frames = 1.0;
        if (reused) {
            frames += m;
        } else if (total > 0.0) {
            vec3 yp;
            vec3 fp = reservoir_sample(hp, hn, resample_texel[k], yp);
            if (fp.r + fp.g + fp.b > 0.0) frames += m;
        }
        resample_sum[k] = total / frames;
    }
}

// After resample_end: this frame's reservoirs, for the next frame.
void reservoir_store(ivec2 q, ivec2 low) {
    if (reservoir_history() < 2u) return;
    uint now = frame.temporal.x & 1u;
    uint count = kept_count();
    for (uint k = 0u; k < count; ++k) {
        float total = resample_reused ? resample_sum[k] : resample_total;
        vec3 g = resample_g[k];
        float p = g.r + g.g + g.b;
        // W = S / p^ with p^ = p / w (the kept sample's weight w; 1 for a reused one).
        float wt = total > 0.0 ? total * resample_weight[k] / p : 0.0;
        uvec2 r = uvec2(RESERVOIR_NONE, 0u);
        if (wt > 0.0 && wt <= RESERVOIR_W_MAX) {
            ivec3 t = resample_texel[k];
            uint bits = floatBitsToUint(wt);
            bits = (bits + 0x7fffu + ((bits >> 16u) & 1u)) & 0xffff0000u;
            r = uvec2(uint(t.x) | (uint(t.y) << 13u) | (uint(t.z) << 26u),
                      bits | uint(resample_frames));
        }
        kept_reservoirs[reservoir_slot(now, q, low, k)] = r;
    }
}
