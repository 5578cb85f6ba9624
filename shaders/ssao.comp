#version 450
#extension GL_GOOGLE_include_directive : require
// Screen-space ambient occlusion (thesis 3.1, Fig. 3.1-3.4; Filion & McNaughton 2008).
//
// For each pixel: reconstruct the surface point x from the depth buffer, take N kernel
// samples s_i = x + R * TBN * k_i in the hemisphere around the normal, the tangent frame
// rotated per pixel by the 4x4 noise texture. A sample is occluded when the visible surface
// p at its screen position is in front of it. The kernel directions are cosine-distributed
// and the lengths |k_i| uniform in (0, 1], so the expected fraction of occluded samples is
// E_w[1 - t(w)/R] over cosine-weighted directions: the same linear falloff the ray-traced
// reference (`bounce reference ao`) integrates.
// Two non-boolean weights: the range term fades occluders farther than R from x to zero at
// 2R (a foreground object far in front is not an occluder), and the normal term removes
// occluders that lie in x's tangent plane (self-occlusion on flat and gently curved
// surfaces).
#include "frame.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = BINDING_SSAO_DEPTH) uniform sampler2D depth_tex;
layout(set = 1, binding = BINDING_SSAO_NORMAL) uniform sampler2D normal_tex;
layout(set = 1, binding = BINDING_SSAO_NOISE) uniform sampler2D noise_tex;
layout(set = 1, binding = BINDING_SSAO_KERNEL, std140) uniform Kernel {
    vec4 kernel[MAX_SSAO_SAMPLES]; // xyz tangent space (z along the normal), |xyz| <= 1
};
layout(set = 1, binding = BINDING_SSAO_OUT, r32f) uniform writeonly image2D ao_out;
layout(push_constant) uniform Params {
    float radius;      // world units
    float bias;        // fraction of the radius
    uint samples;
    float normal_sin;  // sine of the smallest elevation an occluder needs above the tangent plane
    int scale;         // 1: every pixel; 2 (`--ssao-res half`): one pixel per 2x2 block
} pc;

// Half resolution: the estimate at the block's first pixel is written to the whole block,
// so ao_raw stays a full-resolution image (`--view ao-raw`); the blur reads the blocks'
// first pixels only.
void store(ivec2 p, ivec2 size, float ao) {
    for (int k = 0; k < pc.scale * pc.scale; ++k) {
        ivec2 q = p + ivec2(k % pc.scale, k / pc.scale);
        if (all(lessThan(q, size))) imageStore(ao_out, q, vec4(ao));
    }
}

vec3 reconstruct(ivec2 p, float depth) {
    vec2 ndc = (vec2(p) + 0.5) * frame.screen.zw * 2.0 - 1.0;
    vec4 w = frame.inv_view_proj * vec4(ndc, depth, 1.0);
    return w.xyz / w.w;
}

void main() {
    ivec2 ph = ivec2(gl_GlobalInvocationID.xy);
    ivec2 p = ph * pc.scale;
    ivec2 size = ivec2(frame.screen.xy);
    if (any(greaterThanEqual(p, size))) return;
    float d = texelFetch(depth_tex, p, 0).r;
    vec4 nrm = texelFetch(normal_tex, p, 0);
    // Background: nothing to occlude; AO = 1 keeps the buffer finite everywhere.
    bool bg = nrm.w < 0.5 || d <= 0.0;
    if (bg && skip_background()) {
        store(p, size, 1.0);
        return;
    }
    // Measurement mode (--no-background-skip): a stand-in surface, result discarded below.
    d = bg ? 0.5 : d;
    nrm = bg ? vec4(0.0, 0.0, 1.0, 1.0) : nrm;
    vec3 eye = frame.camera_pos.xyz;
    vec3 x = reconstruct(p, d);
    vec3 n = normalize(nrm.xyz);
    vec2 rot = texelFetch(noise_tex, ph % SSAO_NOISE_SIZE, 0).xy;
    vec3 a = abs(n.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
    vec3 t0 = normalize(cross(a, n));
    vec3 b0 = cross(n, t0);
    vec3 t = t0 * rot.x + b0 * rot.y;
    vec3 b = cross(n, t);
    float R = pc.radius;
    float occlusion = 0.0;
    uint count = min(pc.samples, uint(MAX_SSAO_SAMPLES));
    // The transforms are linear, so they are taken apart once per pixel (the same
    // estimator, a third of the arithmetic per sample): a sample's clip position is
    // c0 + k.x ct + k.y cb + k.z cn, and an occluder's homogeneous world position
    // w0 + q.x wx + q.y wy + dq wz (reconstruct() written out).
    vec4 c0 = frame.view_proj * vec4(x, 1.0);
    vec4 ct = frame.view_proj * vec4(t * R, 0.0);
    vec4 cb = frame.view_proj * vec4(b * R, 0.0);
    vec4 cn = frame.view_proj * vec4(n * R, 0.0);
    vec2 ndc_scale = 2.0 * frame.screen.zw;
    vec4 wx = frame.inv_view_proj[0] * ndc_scale.x;
    vec4 wy = frame.inv_view_proj[1] * ndc_scale.y;
    vec4 wz = frame.inv_view_proj[2];
    vec4 w0 = frame.inv_view_proj * vec4(frame.screen.zw - 1.0, 0.0, 1.0);
    for (uint i = 0u; i < count; ++i) {
        vec3 k = kernel[i].xyz;
        vec4 c = c0 + ct * k.x + cb * k.y + cn * k.z;
        if (c.w <= 0.0) continue;
        vec2 uv = (c.xy / c.w) * 0.5 + 0.5;
        // Off-screen samples count as unoccluded (the screen-space method cannot see there).
        if (any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, vec2(1.0)))) continue;
        ivec2 q = clamp(ivec2(uv * frame.screen.xy), ivec2(0), size - 1);
        float dq = texelFetch(depth_tex, q, 0).r;
        if (dq <= 0.0) continue;
        vec4 ow = w0 + wx * float(q.x) + wy * float(q.y) + wz * dq;
        vec3 occ = ow.xyz / ow.w;
        vec3 s = x + (t * k.x + b * k.y + n * k.z) * R;
        // Bias relative to R so the result does not change with the scene's scale.
        if (distance(occ, eye) >= distance(s, eye) - pc.bias * R) continue;
        vec3 v = occ - x;
        float dist = length(v);
        // Guard: an occluder at x itself has no direction.
        if (dist <= 1e-6 * R) continue;
        float range = clamp(2.0 - dist / R, 0.0, 1.0);
        float normal_term = clamp(dot(n, v / dist) / pc.normal_sin, 0.0, 1.0);
        occlusion += range * normal_term;
    }
    float ao = 1.0 - occlusion / float(max(count, 1u));
    store(p, size, bg ? 1.0 : clamp(ao, 0.0, 1.0));
}
