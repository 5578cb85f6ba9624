#version 450
#extension GL_GOOGLE_include_directive : require
// Exact-model reference (`bounce reference indirect`): Eq. 2 summed over EVERY RSM texel
// at every full-resolution pixel, no sampling, no interpolation. Dispatched tile by tile
// (one submission each) so no single submission runs long enough to trip a timeout, and
// over the RSM in bands of rows accumulated into the output: llvmpipe (lavapipe) silently
// stops a shader invocation's loops after about 2^17 iterations, which truncated the sum
// for RSMs larger than ~362^2 when one invocation looped over every texel.
// A point light's six cube faces are summed as one map of 6N rows (row j = row j % N of
// layer j / N), banded the same way.
#define COUNT_GUARDS
#include "indirect_common.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = BINDING_IND_OUT, rgba32f) uniform image2D out_e;
layout(push_constant) uniform Tile {
    ivec2 origin; // first pixel of the tile
    int row0;     // first row (of layers x N) of this band
    int rows;     // rows in this band
} tile;
void main() {
    ivec2 p = tile.origin + ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = ivec2(frame.screen.xy);
    if (any(greaterThanEqual(p, size))) return;
    vec4 nrm = texelFetch(g_normal, p, 0);
    if (nrm.w < 0.5) {
        imageStore(out_e, p, vec4(0.0));
        return;
    }
    vec3 x = texelFetch(g_position, p, 0).xyz;
    int n = int(frame.counts.x);
    int layers = int(frame.light_layers.x);
    vec3 e = tile.row0 == 0 ? vec3(0.0) : imageLoad(out_e, p).rgb;
    int end = min(tile.row0 + tile.rows, n * layers);
    for (int j = tile.row0; j < end; ++j) {
        int layer = j / n;
        ivec2 centre = near_centre(x, layer);
        for (int i = 0; i < n; ++i)
            e += vpl_irradiance(x, nrm.xyz, ivec3(i, j - layer * n, layer), centre, 1.0);
    }
    // The near texels (skipped above, indirect_common.glsl), once, with the first band.
    if (tile.row0 == 0) e += near_field(x, nrm.xyz);
    imageStore(out_e, p, vec4(e, 1.0));
}
