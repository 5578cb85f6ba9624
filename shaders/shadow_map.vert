#version 450
#extension GL_GOOGLE_include_directive : require
// Depth-only rendering from the spot light (shadow map).
#include "frame.glsl"
layout(location = 0) in vec3 in_pos;
void main() {
    gl_Position = frame.light_view_proj * vec4(in_pos, 1.0);
}
