#version 450
#extension GL_GOOGLE_include_directive : require
// Depth-only rendering from the lights (shadow map): one pass per array layer `face` (a
// spot or directional light's one map, a point light's cube faces; every light's layers).
#include "frame.glsl"
layout(push_constant) uniform Push {
    layout(offset = 16) int face; // array layer being rendered
} pc;
layout(location = 0) in vec3 in_pos;
void main() {
    gl_Position = frame.face_view_proj[pc.face] * vec4(in_pos, 1.0);
}
