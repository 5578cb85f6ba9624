#version 450
#extension GL_GOOGLE_include_directive : require
// One-light scenes run this stage compiled with ONE_LIGHT (frame.glsl, light_count).
// variant: ONE_LIGHT
// variant: RESAMPLED_VISIBILITY
// variant: ONE_LIGHT RESAMPLED_VISIBILITY
// Fallback (thesis 3.4): "if no interpolation is possible ... its indirect lighting is
// computed later with a complete light gathering step" — the full Eq. 3 gather at full
// resolution, only for the compacted list of failed pixels (indirect dispatch): the
// interpolation's list (`--fallback gather`) or what the hierarchical fallback's levels
// left (indirect_hier.glsl).
#include "indirect_common.glsl"
#include "indirect_hier.glsl"
layout(local_size_x = FALLBACK_GROUP) in;
layout(set = 1, binding = BINDING_IND_OUT, rgba32f) uniform writeonly image2D out_e;
layout(set = 1, binding = BINDING_IND_LIST, std430) readonly buffer List { uint list[]; };
layout(set = 1, binding = BINDING_IND_COUNTERS, std430) buffer Counters {
    uint fallback_count;
    uint fallback_invocations;
};
layout(push_constant) uniform Params {
    uint mode; // FALLBACK_MODE_GATHER or FALLBACK_MODE_HIER
} pc;
void main() {
    uint i = gl_GlobalInvocationID.x;
    bool hierarchical = pc.mode == FALLBACK_MODE_HIER;
    if (i >= (hierarchical ? hier[HC_LIST2] : fallback_count)) return;
    atomicAdd(fallback_invocations, 1u);
    ivec2 p = pixel_of(hierarchical ? hier[hier_pixel_list(2) + i] : list[i]);
    vec3 x = texelFetch(g_position, p, 0).xyz;
    vec3 n = texelFetch(g_normal, p, 0).xyz;
    // The pixel's own rotation of the pattern (--rotate), as the low-res gather's. A shared
    // one kept the error of the fallback's thin edge lines smooth along the line, but the
    // same along all of them: measured at 256² against the ground truth, the own rotation
    // has 0.4-0.8 points lower indirect RMSE on four scenes (room-side and bunny within
    // 0.01) and lower FLIP on all six (docs/results.md, run E).
    imageStore(out_e, p, vec4(gather(x, n, p, fallback_pattern()), 1.0));
}
