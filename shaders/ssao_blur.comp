#version 450
#extension GL_GOOGLE_include_directive : require
// SSAO blur (thesis 3.1, Fig. 3.4c): a 4x4 average over exactly one tile of the 4x4
// rotation noise, which removes the noise pattern. BLUR_BOX is the thesis' blur;
// BLUR_BILATERAL keeps the same footprint but only averages pixels on the same surface
// (similar normal, close to the centre pixel's tangent plane relative to the SSAO radius),
// so AO does not bleed across silhouettes (no halos behind foreground objects).
#include "frame.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = BINDING_BLUR_IN) uniform sampler2D ao_in;
layout(set = 1, binding = BINDING_BLUR_DEPTH) uniform sampler2D depth_tex;
layout(set = 1, binding = BINDING_BLUR_NORMAL) uniform sampler2D normal_tex;
layout(set = 1, binding = BINDING_BLUR_OUT, r32f) uniform writeonly image2D ao_out;
layout(push_constant) uniform Params {
    float radius;
    uint mode;
    float plane_tolerance; // fraction of the radius
    float normal_power;
} pc;

vec3 reconstruct(ivec2 p, float depth) {
    vec2 ndc = (vec2(p) + 0.5) * frame.screen.zw * 2.0 - 1.0;
    vec4 w = frame.inv_view_proj * vec4(ndc, depth, 1.0);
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
    vec3 xc = reconstruct(p, dc);
    float sum = 0.0;
    float wsum = 0.0;
    for (int dy = -2; dy <= 1; ++dy) {
        for (int dx = -2; dx <= 1; ++dx) {
            ivec2 q = clamp(p + ivec2(dx, dy), ivec2(0), size - 1);
            float ao = texelFetch(ao_in, q, 0).r;
            float w = 1.0;
            if (pc.mode == BLUR_BILATERAL) {
                vec4 nq = texelFetch(normal_tex, q, 0);
                float dq = texelFetch(depth_tex, q, 0).r;
                if (nq.w < 0.5 || dq <= 0.0) continue;
                vec3 xq = reconstruct(q, dq);
                float plane = abs(dot(nc.xyz, xq - xc)) / (pc.plane_tolerance * pc.radius);
                w = pow(max(dot(nc.xyz, nq.xyz), 0.0), pc.normal_power) * exp(-plane * plane);
            }
            sum += ao * w;
            wsum += w;
        }
    }
    // The centre pixel always has weight 1 in both modes, so wsum >= 1 for geometry.
    imageStore(ao_out, p, vec4(bg ? 1.0 : sum / max(wsum, 1e-6)));
}
