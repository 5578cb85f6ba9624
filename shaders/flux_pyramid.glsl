// The flux pyramid's bindings and nodes, shared by flux_pyramid.comp (builds it, level by
// level) and flux_draw.comp (draws texels from it); passes/flux_sampling.rs.
#include "frame.glsl"
#include "flux_sampling.glsl"
layout(set = 1, binding = BINDING_FLX_RSM_FLUX) uniform sampler2DArray rsm_flux;
layout(set = 1, binding = BINDING_FLX_PYRAMID, std430) buffer Pyramid { float pyramid[]; };
layout(set = 1, binding = BINDING_FLX_VPLS, std430) writeonly buffer Vpls {
    uint vpl_header[FLUX_VPL_HEADER];
    uint vpl[];
};
// The pyramid's shape, per level l = 0 (the RSM) .. top (1x1): x = nodes per side
// (ceil(size_{l-1} / 2)), y = where layer 0's nodes start in `pyramid` (FLUX_LEVEL_RSM
// for level 0), z = nodes per layer over all levels >= 1 (layer k starts at k z), w =
// top. Written by the host (passes/flux_sampling.rs, `level_table`). Read from a buffer,
// not from push constants: lavapipe inlines push-constant values found in branch
// conditions and loop bounds and recompiles the shader whenever they change (frame.glsl,
// frame_zero), which a per-level constant would do at every dispatch; the push-constant
// level is only an index.
layout(set = 1, binding = BINDING_FLX_LEVELS, std430) readonly buffer Levels { uvec4 levels[]; };
// The weight of node c of `level` in `layer` (0 outside the level; level 0 is the RSM).
float node(uint level, ivec2 c, uint layer) {
    uvec4 L = levels[level];
    if (any(greaterThanEqual(uvec2(c), uvec2(L.x)))) return 0.0;
    if (L.y == FLUX_LEVEL_RSM)
        return texel_weight(texelFetch(rsm_flux, ivec3(c, int(layer)), 0));
    return pyramid[layer * L.z + L.y + uint(c.y) * L.x + uint(c.x)];
}

