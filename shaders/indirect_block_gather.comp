#version 450
#extension GL_GOOGLE_include_directive : require
// One-light scenes run this stage compiled with ONE_LIGHT (frame.glsl, light_count).
// variant: ONE_LIGHT
// variant: RESAMPLED_VISIBILITY
// variant: ONE_LIGHT RESAMPLED_VISIBILITY
// Hierarchical fallback (indirect_hier.glsl): the full Eq. 3 gather at the pixel that
// claimed each block of `level`, stored in the block table (indirect dispatch over the
// list of claimed blocks). With the claiming pixel's own rotation of the pattern (as the
// low-res gather's, --rotate): the resolve averages up to nine blocks, whose errors then
// average out instead of repeating one shared rotation's (measured with the earlier 4x4 /
// 2x2 blocks on the default scene at 256²: 0.47 points of indirect RMSE worse than the
// full gather with a shared rotation, 0.44 better with each pixel's own).
#include "indirect_common.glsl"
#include "indirect_hier.glsl"
layout(local_size_x = FALLBACK_GROUP) in;
layout(push_constant) uniform Params {
    int level;
} pc;
void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= hier[HC_BLOCKS0 + pc.level]) return;
    uint at = hier_table(pc.level) + 4u * hier[hier_block_list(pc.level) + i];
    ivec2 p = pixel_of(hier[at]);
    vec3 x = texelFetch(g_position, p, 0).xyz;
    vec3 n = texelFetch(g_normal, p, 0).xyz;
    vec3 e = gather(x, n, p, fallback_pattern());
    hier[at + 1u] = floatBitsToUint(e.r);
    hier[at + 2u] = floatBitsToUint(e.g);
    hier[at + 3u] = floatBitsToUint(e.b);
}
