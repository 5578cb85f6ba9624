#version 450
#extension GL_GOOGLE_include_directive : require
// One-light scenes run this stage compiled with ONE_LIGHT (frame.glsl, light_count).
// variant: ONE_LIGHT
// variant: RESAMPLED_VISIBILITY
// variant: ONE_LIGHT RESAMPLED_VISIBILITY
// Temporal gradient of the indirect history (beyond the thesis; --gradient-strata S with
// --accumulate; after A-SVGF, Schied et al. 2018): where has the light changed the
// irradiance that the history holds?
//
// The low-res samples are cut into strata of S x S. Each frame keeps one sample per
// stratum (a hash of the stratum and the frame picks which): its luminance and its
// low-res coordinate. In a frame whose light differs from the previous frame's, the
// stratum's kept sample is gathered again at the same surface point (the history's world
// position and normal of the pixel it shaded), with the same pattern (GATHER_FRAME: the
// previous frame's rotation, offsets and flux seed), against this frame's RSM. Only the
// light differs between the two gathers, so their difference is the light's change
// there, without the sampling noise a new pattern would add. Output per stratum, in the
// previous frame's low-res grid: (now - before, max(now, before)); indirect_temporal.comp
// turns the sums around a pixel's stratum into the share of history it drops (shared.h,
// GRADIENT_GAIN: why the difference stays signed).
//
// An unchanged light (frame.history.y = 0) gathers nothing and writes gradient 0, so a
// still light keeps every history exactly as without gradients. With --flux-samples the
// draw of flux texels changes every frame (flux_draw.comp), so the second gather also sees
// a different draw: its noise then adds to the gradient in frames whose light moved.
uint gradient_frame;
#define GATHER_FRAME gradient_frame
#include "indirect_common.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
// This frame's low-res samples as gathered (before the denoise): rgb, a = 1 on geometry.
layout(set = 2, binding = BINDING_GRD_LOWRES, rgba32f) uniform readonly image2D lowres_now;
// What the previous frame's pixels saw, as the temporal history keeps it.
layout(set = 2, binding = BINDING_GRD_HGEOM, rgba16ui) uniform readonly uimage2D hgeom;
#include "history_geometry.glsl"
// Per stratum: x = the kept sample's luminance, yz = its low-res coordinate, w = 1 when
// kept (0: background or none). Read (last frame's) and rewritten (this frame's) in place,
// each texel by its own invocation.
layout(set = 2, binding = BINDING_GRD_SAMPLES, rgba32f) uniform image2D samples;
layout(set = 2, binding = BINDING_GRD_OUT, rgba32f) uniform writeonly image2D gradient;

// BOUNCE_POISON_INDIRECT: in frames `first` and `first` + 2, every other stratum (the
// even ones for first = 0, the odd ones for first = 1: the kept samples that the odd
// frames gather again are not the ones poisoned in the even frames).
bool poisoned(ivec2 t, uint first) {
    uint f = frame.temporal.x;
    return (frame.temporal.w & uint(TEMPORAL_POISON)) != 0u && (f == first || f == first + 2u) &&
           uint((t.x + t.y) & 1) == first;
}

float luminance(vec3 e) {
    return dot(e, vec3(0.2126, 0.7152, 0.0722));
}

void main() {
    ivec2 t = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(t, imageSize(gradient)))) return;
    int strata = int(frame.history.x);
    int scale = int(frame.counts.y);
    ivec2 size = ivec2(frame.screen.xy);
    vec4 before = imageLoad(samples, t);
    vec2 g = vec2(0.0);
    // (history.y read at a run-time index: a branch on a uniform value would make lavapipe
    // compile a variant per value, frame.glsl's frame_zero.)
    bool moved = frame.history[frame_zero() + 1] != 0u;
    if (moved && frame.temporal.z != 0u && before.w > 0.5) {
        gradient_frame = frame.temporal.x - 1u;
        ivec2 q = ivec2(before.yz);
        ivec2 p = lowres_pixel(q, scale, size);
        vec3 x, n;
        if (history_geometry(p, size, x, n)) {
            float now = luminance(gather(x, n, q, gather_pattern()));
            // BOUNCE_POISON_INDIRECT (tests only): the guard's positive control, a NaN
            // gather in every other stratum of frames 1 and 3.
            if (poisoned(t, 1u)) now = uintBitsToFloat(0x7fc00000u);
            // Guard: a non-finite gather says nothing about the change (gradient 0, as the
            // temporal pass's own guard keeps such values out of the history).
            if (!isnan(now) && !isinf(now)) g = vec2(now - before.x, max(now, before.x));
        }
    }
    imageStore(gradient, t, vec4(g, 0.0, 0.0));
    // This frame's sample of the stratum, for the next frame's gradient.
    uint h = pcg_hash(uint(t.x) * 73856093u ^ uint(t.y) * 19349663u ^
                      frame.temporal.x * 83492791u);
    ivec2 q = t * strata + ivec2(int(h % uint(strata)), int((h / uint(strata)) % uint(strata)));
    vec4 keep = vec4(0.0);
    if (all(lessThan(q, imageSize(lowres_now)))) {
        vec4 e = imageLoad(lowres_now, q);
        float l = luminance(e.rgb);
        // (Tests only: a NaN sample kept in every other stratum of frames 0 and 2.)
        if (poisoned(t, 0u)) l = uintBitsToFloat(0x7fc00000u);
        if (e.a > 0.5 && !isnan(l) && !isinf(l)) keep = vec4(l, vec2(q), 1.0);
    }
    imageStore(samples, t, keep);
}
