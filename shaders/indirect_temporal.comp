#version 450
#extension GL_GOOGLE_include_directive : require
// Temporal accumulation of the indirect irradiance (beyond the thesis;
// `--accumulate N`): after the fallback, each pixel's irradiance is averaged with its
// history, the running mean of up to N frames at the point it shows, found by reprojecting
// its world position with the previous frame's camera. The per-frame pattern rotation
// (pattern_rotation, indirect_common.glsl) makes the frames' sampling errors differ, so
// the mean converges towards the Eq. 2 sum the samples estimate. History is rejected
// (the pixel starts over from this frame) where the previous frame's pixel saw another
// surface: see TEMPORAL_* in shared.h. Where the light changed the irradiance, the
// temporal gradient (--gradient-strata, indirect_gradient.comp) drops that share of the
// history; without gradients a moving light keeps the history, and its irradiance follows
// the light with a lag of up to N frames (an exponential mean with weight 1/N once N
// frames are averaged).
//
// The means are a ping-pong pair (the renderer swaps the descriptor sets every frame):
// this frame reads mean A at the reprojected pixels and writes mean B at its own. The
// geometry (what each pixel saw, history_geometry.glsl) is one image: read here at the
// reprojected pixels, then rewritten from this frame's G-buffer by temporal_geometry.comp,
// the pass's second dispatch.
#include "frame.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = BINDING_TMP_INDIRECT, rgba32f) uniform image2D indirect_img;
layout(set = 1, binding = BINDING_TMP_GPOS) uniform sampler2D g_position;
layout(set = 1, binding = BINDING_TMP_GNORMAL) uniform sampler2D g_normal;
// rgb = mean irradiance, a = frames in the mean (fp16: HISTORY_HALF_MAX below)
layout(set = 1, binding = BINDING_TMP_HIST_IN, rgba16f) uniform readonly image2D hist_in;
layout(set = 1, binding = BINDING_TMP_HIST_OUT, rgba16f) uniform writeonly image2D hist_out;
layout(set = 1, binding = BINDING_TMP_HGEOM, rgba16ui) uniform readonly uimage2D hgeom;
// --gradient-strata: per stratum of the previous frame's low-res grid (change, max);
// indirect_gradient.comp. A 1x1 stand-in of zeros without gradients.
layout(set = 1, binding = BINDING_TMP_GRADIENT, rgba32f) uniform readonly image2D gradient;

#include "temporal_history.glsl"

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = ivec2(frame.screen.xy);
    if (any(greaterThanEqual(p, size))) return;
    vec4 nrm = texelFetch(g_normal, p, 0);
    if (nrm.w < 0.5) {
        // Background: no history to keep (the irradiance there is 0 and unused).
        imageStore(hist_out, p, vec4(0.0));
        return;
    }
    vec4 x = texelFetch(g_position, p, 0);
    vec3 n = nrm.xyz;
    vec4 cur = imageLoad(indirect_img, p);
    vec3 e = cur.rgb;
    // BOUNCE_POISON_INDIRECT (tests only): the guard's positive control. In frames 0 and 2
    // every fourth pixel of every fourth row arrives as NaN, as if a pass before had made it.
    // In frame 1 the pixels at (2, 2) off them arrive as 1e6, beyond fp16's range.
    bool poison = (frame.temporal.w & uint(TEMPORAL_POISON)) != 0u;
    if (poison && (frame.temporal.x == 0u || frame.temporal.x == 2u) &&
        all(equal(p % ivec2(4), ivec2(0))))
        e = vec3(uintBitsToFloat(0x7fc00000u));
    if (poison && frame.temporal.x == 1u && all(equal(p % ivec2(4), ivec2(2))))
        e = vec3(1e6);
    // Guard: a non-finite irradiance (NaN or Inf from any pass before) never enters the
    // history. The pixel keeps its history as it is (this frame does not count), or without
    // one shows 0 and has no frames yet; so the history holds finite values only.
    bool finite = !any(isnan(e)) && !any(isinf(e));
    if (!finite) e = vec3(0.0);
    float counted = finite ? 1.0 : 0.0;
    float frames = 0.0;
    // HISTORY_FILLED (indirect_interpolate_history.comp): the interpolation failed here and
    // the pixel took its history instead of a fallback gather; this frame adds nothing.
    bool filled = cur.a > 1.5;
    if (filled) {
        e = vec3(0.0);
        counted = 0.0;
    }
    ivec2 q;
    if (history_pixel(x, n, size, q)) {
        vec4 h = imageLoad(hist_in, q);
        // The light's change drops that share of the history's frames (their weight in the
        // mean), so that where the light changed the new frame counts more.
        // (A pixel that took its history keeps its count: the next frame adds none, so
        // the history stays as mature as it was for the fill's test.)
        float kept = filled ? h.a : min(h.a, float(frame.temporal.y) - 1.0);
        frames = kept * (1.0 - history_drop(q));
        // (TEMPORAL_FROZEN: the frozen-history positive control keeps the history as is.)
        bool keep = (frame.temporal.w & uint(TEMPORAL_FROZEN)) != 0u || !finite || filled;
        e = mix(h.rgb, e, keep ? 0.0 : 1.0 / (frames + 1.0));
        if ((frame.temporal.w & uint(TEMPORAL_FROZEN)) != 0u) counted = 1.0;
    }
    // Guard: the mean is stored as fp16, whose largest finite value is 65504; beyond it
    // Vulkan lets the conversion give Inf (or the largest value: the rounding is the
    // implementation's), and an Inf would then stay in the history. It is clamped to
    // HISTORY_HALF_MAX (an irradiance of 65504 W/m^2 is far beyond any indirect light of
    // the shipped scenes, whose means are below 10). This frame's pixel shows e as
    // computed. Provoked by temporal::non_finite_irradiance_never_enters_the_history
    // (BOUNCE_POISON_INDIRECT's 1e6 in frame 1); lavapipe's own conversion saturates, so
    // there the test passes without the clamp too (measured).
    vec3 kept_mean = clamp(e, vec3(-HISTORY_HALF_MAX), vec3(HISTORY_HALF_MAX));
    imageStore(hist_out, p, vec4(kept_mean, frames + counted));
    imageStore(indirect_img, p, vec4(e, cur.a));
}
