#version 450
#extension GL_GOOGLE_include_directive : require
// Reflective shadow map (thesis 3.2): the scene from the light. One pass per layer of the
// array (a spot or directional light's one map, a point light's cube faces; every light's
// layers), into array layer `face`.
#include "frame.glsl"
layout(push_constant) uniform Push {
    vec4 albedo; // the fragment shader's material albedo
    int face;    // array layer being rendered
} pc;
layout(location = 0) in vec3 in_pos;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 0) out vec3 out_world;
layout(location = 1) out vec3 out_normal;
layout(location = 2) out vec2 out_uv;
void main() {
    out_world = in_pos;
    out_normal = in_normal;
    out_uv = in_uv;
    gl_Position = frame.face_view_proj[pc.face] * vec4(in_pos, 1.0);
}
