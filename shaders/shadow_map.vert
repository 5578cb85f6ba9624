#version 450
#extension GL_GOOGLE_include_directive : require
// Depth-only rendering from the light (shadow map): one pass for a spot light, one per
// cube face (array layer `face`) for a point light.
#include "frame.glsl"
layout(push_constant) uniform Push {
    layout(offset = 16) int face; // cube face / array layer being rendered
} pc;
layout(location = 0) in vec3 in_pos;
void main() {
    gl_Position = frame.face_view_proj[pc.face] * vec4(in_pos, 1.0);
}
