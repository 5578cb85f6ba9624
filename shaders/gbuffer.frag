#version 450
#extension GL_GOOGLE_include_directive : require
// G-buffer MRT (thesis Fig. 4.1-4.2): normal, albedo, world position, light-space position.
#include "frame.glsl"
layout(set = 1, binding = BINDING_ALBEDO_TEXTURE) uniform sampler2D albedo_tex;
layout(push_constant) uniform Material {
    vec4 albedo; // rgb linear reflectance, a unused
} material;
layout(location = 0) in vec3 in_world;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 0) out vec4 out_normal;   // xyz world normal, w = 1 where geometry
layout(location = 1) out vec4 out_albedo;   // rgb linear albedo
layout(location = 2) out vec4 out_position; // xyz world position, w = distance to camera
layout(location = 3) out vec4 out_lightpos; // light clip-space position (not divided)
void main() {
    vec3 n = in_normal;
    float len2 = dot(n, n);
    // Guard: interpolated normals can vanish (opposite vertex normals); fall back to the
    // geometric normal from screen-space derivatives so the buffer never holds NaN.
    if (!(len2 > 1e-12)) {
        n = cross(dFdx(in_world), dFdy(in_world));
        len2 = dot(n, n);
        n = len2 > 0.0 ? n : vec3(0.0, 1.0, 0.0);
        len2 = max(dot(n, n), 1e-30);
    }
    n *= inversesqrt(len2);
    // Two-sided surfaces: the stored normal faces the camera (winding-independent, so open
    // meshes and inverted winding shade the same).
    if (dot(n, frame.camera_pos.xyz - in_world) < 0.0) n = -n;
    out_normal = vec4(n, 1.0);
    out_albedo = vec4(material.albedo.rgb * texture(albedo_tex, in_uv).rgb, 1.0);
    out_position = vec4(in_world, distance(in_world, frame.camera_pos.xyz));
    out_lightpos = frame.light_view_proj * vec4(in_world, 1.0);
}
