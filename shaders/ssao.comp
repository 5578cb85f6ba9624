#version 450
#extension GL_GOOGLE_include_directive : require
// Screen-space ambient occlusion (thesis 3.1, Fig. 3.1-3.4; Filion & McNaughton 2008).
//
// For each pixel: reconstruct the surface point x from the depth buffer and estimate the
// occluded fraction of its hemisphere with N kernel samples (ssao_estimate.glsl), the
// tangent frame rotated per pixel by the 4x4 noise texture (at half resolution by its
// top-left 2x2, ssao_common.glsl).
#include "frame.glsl"
#include "ssao_common.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = BINDING_SSAO_DEPTH) uniform sampler2D depth_tex;
layout(set = 1, binding = BINDING_SSAO_NORMAL) uniform sampler2D normal_tex;
layout(set = 1, binding = BINDING_SSAO_NOISE) uniform sampler2D noise_tex;
layout(set = 1, binding = BINDING_SSAO_KERNEL, std140) uniform Kernel {
    vec4 kernel[MAX_SSAO_SAMPLES]; // xyz tangent space (z along the normal), |xyz| <= 1
};
layout(set = 1, binding = BINDING_SSAO_OUT, r32f) uniform writeonly image2D ao_out;
#include "ssao_estimate.glsl"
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

// The pixel's own position: its centre's NDC through the inverse view-projection.
vec3 pixel_position(ivec2 p, float depth) {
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
    ssao_setup_reconstruct();
    vec3 x = pixel_position(p, d);
    vec3 n = normalize(nrm.xyz);
    vec2 rot = texelFetch(noise_tex, ph % ssao_noise_period(pc.scale), 0).xy;
    uint count = min(pc.samples, uint(MAX_SSAO_SAMPLES));
    float occlusion = ssao_occlusion(x, n, rot, pc.radius, pc.bias, pc.normal_sin, count);
    float ao = 1.0 - occlusion / float(max(count, 1u));
    store(p, size, bg ? 1.0 : clamp(ao, 0.0, 1.0));
}
