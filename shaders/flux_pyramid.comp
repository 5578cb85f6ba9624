#version 450
#extension GL_GOOGLE_include_directive : require
// Flux importance sampling over the whole RSM (beyond the thesis; the
// thesis' own future work; --flux-samples M), stage 1 of 2: level `level` >= 1 of a sum
// pyramid of the RSM's flux, one pyramid per layer: each node sums its (up to) four
// children of the level below; level 0 is the RSM itself, a texel weighing r + g + b of
// its flux (0 for an empty texel). One dispatch per level, finest first. Stage 2:
// flux_draw.comp.
#include "flux_pyramid.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(push_constant) uniform Params {
    uint level;
} pc;

void main() {
    uvec4 L = levels[pc.level];
    uvec2 c = gl_GlobalInvocationID.xy;
    if (any(greaterThanEqual(c, uvec2(L.x)))) return;
    uint z = gl_GlobalInvocationID.z;
    ivec2 b = 2 * ivec2(c);
    uint l = pc.level - 1u;
    pyramid[z * L.z + L.y + c.y * L.x + c.x] =
        node(l, b, z) + node(l, b + ivec2(1, 0), z) + node(l, b + ivec2(0, 1), z) +
        node(l, b + ivec2(1, 1), z);
}
