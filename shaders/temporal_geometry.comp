#version 450
#extension GL_GOOGLE_include_directive : require
// The temporal history's geometry for the next frame (history_geometry.glsl): after the
// accumulation has read the previous frame's at its reprojected pixels, each pixel stores
// what it sees now (the G-buffer's distance to the camera and normal; 0 on the
// background). The second dispatch of the indirect_temporal pass.
#include "frame.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = BINDING_TMP_GPOS) uniform sampler2D g_position;
layout(set = 1, binding = BINDING_TMP_GNORMAL) uniform sampler2D g_normal;
layout(set = 1, binding = BINDING_TMP_HGEOM, rgba16ui) uniform uimage2D hgeom;
#include "history_geometry.glsl"

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, ivec2(frame.screen.xy)))) return;
    vec4 nrm = texelFetch(g_normal, p, 0);
    float dist = texelFetch(g_position, p, 0).w;
    imageStore(hgeom, p, nrm.w < 0.5 ? uvec4(0u) : encode_history_geometry(dist, nrm.xyz));
}
