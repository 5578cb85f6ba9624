#version 450
#extension GL_GOOGLE_include_directive : require
// Fallback (thesis 3.4): "if no interpolation is possible ... its indirect lighting is
// computed later with a complete light gathering step" — the full Eq. 3 gather at full
// resolution, only for the compacted list of failed pixels (indirect dispatch).
#include "indirect_common.glsl"
layout(local_size_x = FALLBACK_GROUP) in;
layout(set = 1, binding = BINDING_IND_OUT, rgba32f) uniform writeonly image2D out_e;
layout(set = 1, binding = BINDING_IND_LIST, std430) readonly buffer List { uint list[]; };
layout(set = 1, binding = BINDING_IND_COUNTERS, std430) buffer Counters {
    uint fallback_count;
    uint fallback_invocations;
};
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= fallback_count) return;
    atomicAdd(fallback_invocations, 1u);
    uint w = uint(frame.screen.x);
    ivec2 p = ivec2(list[i] % w, list[i] / w);
    vec3 x = texelFetch(g_position, p, 0).xyz;
    vec3 n = texelFetch(g_normal, p, 0).xyz;
    // One rotation for every fallback pixel (not its own): the fallback is not denoised, and
    // a per-pixel rotation would leave its thin edge lines speckled; a shared one keeps their
    // error smooth along the line, as without --rotate.
    imageStore(out_e, p, vec4(gather(x, n, ivec2(0)), 1.0));
}
