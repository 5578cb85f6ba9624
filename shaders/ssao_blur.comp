#version 450
#extension GL_GOOGLE_include_directive : require
// SSAO blur (thesis 3.1, Fig. 3.4c): a 4x4 average over exactly one tile of the 4x4
// rotation noise, which removes the noise pattern (at half resolution a 3x3 tent over the
// 2x2 noise period; ssao_common.glsl). BLUR_BOX is the thesis' blur;
// BLUR_BILATERAL keeps the same footprint but only averages pixels on the same surface
// (similar normal, close to the centre pixel's tangent plane relative to the SSAO radius),
// so AO does not bleed across silhouettes (no halos behind foreground objects).
// Separable (the default at `--ssao-res full`, `--ssao-blur-kernel separable`): the 4x4 footprint as a row of
// four (pc.step = (1, 0)) and then a column of four (pc.step = (0, 1)), 8 taps instead of
// 16; exact for the box blur, and for the bilateral blur the usual separable
// approximation (each pass weighs its taps against that pass's centre pixel).
// `2d` (pc.step = (0, 0)): the 16 taps in one pass (ssao_blur_tiled.comp: the same taps
// from shared memory).
// Half resolution (pc.scale = 2, the default `--ssao-res half`): the pass works on the
// grid of the 2x2 blocks' first pixels (G-buffer pixel = scale * p), always with the 2D
// 3x3 tent, and writes a half-resolution image. ssao_upsample.comp then brings it to full
// resolution.
#include "frame.glsl"
#include "ssao_common.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
// A full-resolution image: ao_raw, or the rows pass's output for the columns pass.
layout(set = 1, binding = BINDING_BLUR_IN) uniform sampler2D ao_in;
layout(set = 1, binding = BINDING_BLUR_DEPTH) uniform sampler2D depth_tex;
layout(set = 1, binding = BINDING_BLUR_NORMAL) uniform sampler2D normal_tex;
layout(set = 1, binding = BINDING_BLUR_OUT, r32f) uniform writeonly image2D ao_out;
layout(push_constant) uniform Params {
    float radius;
    uint mode;
    float plane_tolerance; // fraction of the radius
    int scale;             // 2 (`--ssao-res half`): blur the half-resolution estimate
    ivec2 step;            // (0, 0): the 2D kernel; else one axis of the separable one
    float bias;            // the SSAO estimator's (ssao_upsample.comp's refinement only)
    uint samples;
    float normal_sin;
    uint refine_below;
} pc;

void main() {
    ivec2 ph = ivec2(gl_GlobalInvocationID.xy);
    ivec2 out_size = imageSize(ao_out);
    if (any(greaterThanEqual(ph, out_size))) return;
    ivec2 size = ivec2(frame.screen.xy);
    ivec2 p = ph * pc.scale; // G-buffer pixel
    vec4 nc = texelFetch(normal_tex, p, 0);
    float dc = texelFetch(depth_tex, p, 0).r;
    bool bg = nc.w < 0.5 || dc <= 0.0;
    if (bg && skip_background()) {
        imageStore(ao_out, ph, vec4(1.0));
        return;
    }
    // Measurement mode (--no-background-skip): a stand-in surface, result discarded below.
    dc = bg ? 0.5 : dc;
    nc = bg ? vec4(0.0, 0.0, 1.0, 1.0) : nc;
    ssao_setup_reconstruct();
    vec3 xc = reconstruct(p, dc);
    bool bilateral = pc.mode == BLUR_BILATERAL;
    float inv_tol = 1.0 / (pc.plane_tolerance * pc.radius);
    bool separable = any(notEqual(pc.step, ivec2(0)));
    int n = ssao_blur_taps(pc.scale);
    int taps = separable ? n : n * n;
    float sum = 0.0;
    float wsum = 0.0;
    for (int k = 0; k < taps; ++k) {
        // Along the pass's axis, or over the n x n footprint.
        ivec2 i = separable ? ivec2(k) : ivec2(k % n, k / n);
        ivec2 o = ivec2(ssao_blur_offset(pc.scale, i.x), ssao_blur_offset(pc.scale, i.y));
        o = separable ? pc.step * o.x : o;
        float w = separable ? ssao_blur_weight(pc.scale, i.x)
                            : ssao_blur_weight(pc.scale, i.x) * ssao_blur_weight(pc.scale, i.y);
        ivec2 qh = clamp(ph + o, ivec2(0), out_size - 1);
        ivec2 q = min(qh * pc.scale, size - 1); // G-buffer pixel
        float ao = texelFetch(ao_in, q, 0).r;
        if (bilateral) {
            vec4 nq = texelFetch(normal_tex, q, 0);
            float dq = texelFetch(depth_tex, q, 0).r;
            if (nq.w < 0.5 || dq <= 0.0) continue;
            w *= ssao_surface_weight(nc.xyz, xc, nq.xyz, reconstruct(q, dq), inv_tol);
        }
        sum += ao * w;
        wsum += w;
    }
    // The centre pixel always has weight >= 1 in both modes, so wsum >= 1 for geometry.
    imageStore(ao_out, ph, vec4(bg ? 1.0 : sum / max(wsum, 1e-6)));
}
