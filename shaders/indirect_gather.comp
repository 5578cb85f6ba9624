#version 450
#extension GL_GOOGLE_include_directive : require
// One-light scenes run this stage compiled with ONE_LIGHT (frame.glsl, light_count).
// variant: ONE_LIGHT
// variant: RESAMPLED_VISIBILITY
// variant: ONE_LIGHT RESAMPLED_VISIBILITY
// Indirect gather (thesis 3.3) on a grid of one sample per `scale` x `scale` pixels
// (thesis 3.4: "compute the indirect illumination for a low-resolution camera view").
// Sample (i, j) shades the G-buffer pixel at the centre of its block (lowres_pixel).
#include "indirect_common.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = BINDING_IND_OUT, rgba32f) uniform writeonly image2D out_e;

void main() {
    ivec2 q = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(q, imageSize(out_e)))) return;
    int scale = int(frame.counts.y);
    ivec2 size = ivec2(frame.screen.xy);
    ivec2 p = lowres_pixel(q, scale, size);
    vec4 nrm = texelFetch(g_normal, p, 0);
    bool bg = nrm.w < 0.5;
    if (bg && skip_background()) {
        imageStore(out_e, q, vec4(0.0)); // no geometry: unusable for interpolation
        return;
    }
    vec3 x = texelFetch(g_position, p, 0).xyz;
    vec3 e = gather(x, bg ? vec3(0.0, 0.0, 1.0) : nrm.xyz, q, gather_pattern());
    // Measurement mode computes the background too and discards it.
    imageStore(out_e, q, bg ? vec4(0.0) : vec4(e, 1.0));
}
