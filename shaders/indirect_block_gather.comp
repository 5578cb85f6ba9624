#version 450
#extension GL_GOOGLE_include_directive : require
// Hierarchical fallback (indirect_hier.glsl): the full Eq. 3 gather at the pixel that
// claimed each block of `level`, stored in the block table (indirect dispatch over the
// list of claimed blocks).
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
    vec3 e = gather(x, n, ivec2(0)); // the fallback's shared rotation
    hier[at + 1u] = floatBitsToUint(e.r);
    hier[at + 2u] = floatBitsToUint(e.g);
    hier[at + 3u] = floatBitsToUint(e.b);
}
