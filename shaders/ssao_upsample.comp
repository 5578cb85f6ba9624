#version 450
#extension GL_GOOGLE_include_directive : require
// Half-resolution SSAO (`--ssao-res half`): the blurred half-resolution AO (one value per
// 2x2 block, estimated at the block's first pixel) to full resolution, depth-aware: each
// pixel takes the four nearest blocks with bilinear weights times the bilateral blur's
// surface weight (normal^8 and the distance to the pixel's tangent plane relative to the
// SSAO radius, as in ssao_blur.comp), so AO does not bleed across silhouettes. A pixel
// none of whose four blocks is on its surface (a sliver thinner than a block) takes its
// own block's value.
#include "frame.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = BINDING_BLUR_IN) uniform sampler2D ao_half;
layout(set = 1, binding = BINDING_BLUR_DEPTH) uniform sampler2D depth_tex;
layout(set = 1, binding = BINDING_BLUR_NORMAL) uniform sampler2D normal_tex;
layout(set = 1, binding = BINDING_BLUR_OUT, r32f) uniform writeonly image2D ao_out;
layout(push_constant) uniform Params {
    float radius;
    uint mode;
    float plane_tolerance; // fraction of the radius
    int scale;             // 2
    ivec2 step;
} pc;

vec4 w0, wx, wy, wz;
vec3 reconstruct(ivec2 p, float depth) {
    vec4 w = w0 + wx * float(p.x) + wy * float(p.y) + wz * depth;
    return w.xyz / w.w;
}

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
    vec2 ndc_scale = 2.0 * frame.screen.zw;
    wx = frame.inv_view_proj[0] * ndc_scale.x;
    wy = frame.inv_view_proj[1] * ndc_scale.y;
    wz = frame.inv_view_proj[2];
    w0 = frame.inv_view_proj * vec4(frame.screen.zw - 1.0, 0.0, 1.0);
    vec3 xc = reconstruct(p, dc);
    float inv_tol = 1.0 / (pc.plane_tolerance * pc.radius);
    ivec2 hsize = textureSize(ao_half, 0);
    // Block centres sit at the blocks' first pixels: block h estimates pixel scale * h.
    vec2 f = vec2(p) / float(pc.scale);
    ivec2 i0 = ivec2(floor(f));
    vec2 t = f - vec2(i0);
    float sum = 0.0;
    float wsum = 0.0;
    for (int k = 0; k < 4; ++k) {
        ivec2 o = ivec2(k & 1, k >> 1);
        ivec2 h = clamp(i0 + o, ivec2(0), hsize - 1);
        ivec2 q = min(h * pc.scale, size - 1);
        vec4 nq = texelFetch(normal_tex, q, 0);
        float dq = texelFetch(depth_tex, q, 0).r;
        if (nq.w < 0.5 || dq <= 0.0) continue;
        float plane = abs(dot(nc.xyz, reconstruct(q, dq) - xc)) * inv_tol;
        float c = max(dot(nc.xyz, nq.xyz), 0.0);
        c *= c;
        c *= c;
        c *= c;
        float bil = (o.x == 1 ? t.x : 1.0 - t.x) * (o.y == 1 ? t.y : 1.0 - t.y);
        float w = bil * c * exp(-plane * plane);
        sum += w * texelFetch(ao_half, h, 0).r;
        wsum += w;
    }
    // Guard: no block on this surface (or weights underflowing): the own block's value.
    float own = texelFetch(ao_half, min(p / pc.scale, hsize - 1), 0).r;
    float ao = wsum > 1e-6 ? sum / wsum : own;
    imageStore(ao_out, p, vec4(bg ? 1.0 : ao));
}
