#version 450
#extension GL_GOOGLE_include_directive : require
// Half-resolution SSAO (`--ssao-res half`): the blurred half-resolution AO (one value per
// 2x2 block, estimated at the block's first pixel) to full resolution, depth-aware: each
// pixel takes the four nearest blocks with bilinear weights times the bilateral blur's
// surface weight (ssao_surface_weight), so AO does not bleed across silhouettes.
//
// Edge refinement (pc.refine_below > 0): a pixel with fewer than refine_below of its four
// blocks on its own surface (surface weight > 1/2) sits at a crease or a silhouette, where
// the blocks it can use lie farther from the edge than it does: interpolating them
// brightens contact shadows. Such a pixel estimates its AO itself instead, with the
// SSAO kernel at each of the four rotations of the half-resolution noise period (4x the
// samples, the rotations its tent blur would have averaged), unblurred. About 6 % of the
// default view's geometry pixels (the room's creases, the box bases).
// No shared memory, on purpose: packing the refinement per workgroup, or loading the
// blocks once per workgroup and fusing the tent blur in (both give the same image), was
// slower on lavapipe, which runs every invocation of a shader with a barrier as a
// coroutine (measured at 1024x768: a store-only pass 3.3 ms without a barrier in the
// shader, 80 ms with one; the fused, packed pass 0.65x the full-resolution SSAO's time,
// this one 0.58x). On a GPU the packed form would be the one to measure.
// Without refinement, a pixel none of whose four blocks is on its surface (a sliver thinner
// than a block) takes its own block's value.
#include "frame.glsl"
#include "ssao_common.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = BINDING_BLUR_IN) uniform sampler2D ao_half;
layout(set = 1, binding = BINDING_BLUR_DEPTH) uniform sampler2D depth_tex;
layout(set = 1, binding = BINDING_BLUR_NORMAL) uniform sampler2D normal_tex;
layout(set = 1, binding = BINDING_BLUR_OUT, r32f) uniform writeonly image2D ao_out;
layout(set = 1, binding = BINDING_BLUR_NOISE) uniform sampler2D noise_tex;
layout(set = 1, binding = BINDING_BLUR_KERNEL, std140) uniform Kernel {
    vec4 kernel[MAX_SSAO_SAMPLES];
};
#include "ssao_estimate.glsl"
layout(push_constant) uniform Params {
    float radius;
    uint mode;
    float plane_tolerance; // fraction of the radius
    int scale;             // 2
    ivec2 step;
    float bias;            // the SSAO estimator's (fraction of the radius)
    uint samples;          // the SSAO kernel's size
    float normal_sin;
    uint refine_below;     // 0: no refinement
} pc;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = ivec2(frame.screen.xy);
    if (any(greaterThanEqual(p, size))) return;
    vec4 nc = texelFetch(normal_tex, p, 0);
    float dc = texelFetch(depth_tex, p, 0).r;
    bool bg = nc.w < 0.5 || dc <= 0.0;
    if (bg && skip_background()) {
        imageStore(ao_out, p, vec4(1.0));
        return;
    }
    // Measurement mode (--no-background-skip): a stand-in surface, result discarded below.
    dc = bg ? 0.5 : dc;
    nc = bg ? vec4(0.0, 0.0, 1.0, 1.0) : nc;
    ssao_setup_reconstruct();
    vec3 xc = reconstruct(p, dc);
    float inv_tol = 1.0 / (pc.plane_tolerance * pc.radius);
    ivec2 hsize = textureSize(ao_half, 0);
    // Block centres sit at the blocks' first pixels: block h estimates pixel scale * h.
    vec2 f = vec2(p) / float(pc.scale);
    ivec2 i0 = ivec2(floor(f));
    vec2 t = f - vec2(i0);
    float sum = 0.0;
    float wsum = 0.0;
    uint on_surface = 0u;
    for (int k = 0; k < 4; ++k) {
        ivec2 o = ivec2(k & 1, k >> 1);
        ivec2 h = clamp(i0 + o, ivec2(0), hsize - 1);
        ivec2 q = min(h * pc.scale, size - 1);
        vec4 nq = texelFetch(normal_tex, q, 0);
        float dq = texelFetch(depth_tex, q, 0).r;
        if (nq.w < 0.5 || dq <= 0.0) continue;
        float s = ssao_surface_weight(nc.xyz, xc, nq.xyz, reconstruct(q, dq), inv_tol);
        on_surface += s > 0.5 ? 1u : 0u;
        float bil = (o.x == 1 ? t.x : 1.0 - t.x) * (o.y == 1 ? t.y : 1.0 - t.y);
        float w = bil * s;
        sum += w * texelFetch(ao_half, h, 0).r;
        wsum += w;
    }
    float ao;
    if (!bg && on_surface < pc.refine_below) {
        uint count = min(pc.samples, uint(MAX_SSAO_SAMPLES));
        vec3 n = normalize(nc.xyz);
        float occlusion = 0.0;
        int period = ssao_noise_period(pc.scale);
        for (int j = 0; j < period * period; ++j) {
            vec2 rot = texelFetch(noise_tex, ivec2(j % period, j / period), 0).xy;
            occlusion += ssao_occlusion(xc, n, rot, pc.radius, pc.bias, pc.normal_sin, count);
        }
        ao = clamp(1.0 - occlusion / float(max(count, 1u) * uint(period * period)), 0.0, 1.0);
    } else {
        // Guard: no block on this surface (or weights underflowing): the own block's value.
        float own = texelFetch(ao_half, min(p / pc.scale, hsize - 1), 0).r;
        ao = wsum > 1e-6 ? sum / wsum : own;
    }
    imageStore(ao_out, p, vec4(bg ? 1.0 : ao));
}
