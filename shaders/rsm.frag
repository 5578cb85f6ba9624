#version 450
#extension GL_GOOGLE_include_directive : require
// Reflective shadow map (thesis 3.2, Fig. 3.5-3.6): world position, normal and reflected
// flux of the surface seen through each texel; the depth attachment is the shadow map.
//
// Flux = albedo * I * spot(angle) * solid angle of the texel, where the solid angle of a
// texel of a perspective map with half-angle h and N texels is (2 tan h / N)^2 cos^3(a), a
// the angle to the map's axis. The texels' solid angles sum to the frustum's, so the
// indirect light does not change with the RSM resolution.
// Cube faces (a point light, or a spot wider than WIDE_SPOT_DEG): the same with h = 45
// degrees (texel (2 / N)^2) and a the angle to the axis of the cube face being rendered
// (material.face); the six faces' texels sum to 4 pi. A point light has spot = 1, a wide
// spot its cone falloff (faces wholly outside the cone are not rendered at all).
// A directional light: the texel is a square of t = spot_cos.w world units across the
// light, so it intercepts E t^2 of the irradiance E (light_radiance), and flux = albedo * E
// * t^2, whatever the surface's angle (its area is t^2 / cos).
// Several lights: the layer being rendered (material.face, of the whole array) is one of
// light li's (layer_light), and that light's parameters apply.
// flux.a = the world area of the patch the texel sees (solid angle * d^2 / cos), used by
// the gather as the guard against the 1/|x - x_p|^4 singularity.
#include "frame.glsl"
layout(set = 1, binding = BINDING_ALBEDO_TEXTURE) uniform sampler2D albedo_tex;
layout(push_constant) uniform Material {
    vec4 albedo;
    int face; // array layer being rendered (of all lights' layers)
} material;
layout(location = 0) in vec3 in_world;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 0) out vec4 out_position; // xyz world, w = 1 where geometry
layout(location = 1) out vec4 out_normal;   // xyz, facing the light
layout(location = 2) out vec4 out_flux;     // rgb reflected flux (W), a = patch area

void main() {
    int li = layer_light(material.face);
    vec3 d = in_world - frame.light_pos[li].xyz;
    float dist2 = max(dot(d, d), 1e-30);
    vec3 l = d * inversesqrt(dist2);
    bool directional = is_directional_light(li);
    if (directional) {
        l = frame.light_dir[li].xyz;
        dist2 = 1.0; // omega below is then the texel's area t^2
    }
    vec3 n = in_normal;
    float len2 = dot(n, n);
    n = len2 > 1e-12 ? n * inversesqrt(len2) : -l;
    // Two-sided: the normal faces the light.
    if (dot(n, l) > 0.0) n = -n;
    float cos_surface = max(dot(n, -l), 0.0);
    vec3 axis = light_uses_cube(li) ? cube_face_axis(material.face - light_first_layer(li))
                                    : frame.light_dir[li].xyz;
    float cos_axis = directional ? 1.0 : max(dot(l, axis), 0.0);
    float spot = 1.0;
    if (frame.light_info[li].x == LIGHT_SPOT) {
        float ang = acos(clamp(dot(l, frame.light_dir[li].xyz), -1.0, 1.0));
        float inner = acos(frame.spot_cos[li].x), outer = acos(frame.spot_cos[li].y);
        spot = clamp((outer - ang) / max(outer - inner, 1e-6), 0.0, 1.0);
    }
    float texel = frame.spot_cos[li].w; // 2 tan(h) / N
    float omega = texel * texel * cos_axis * cos_axis * cos_axis;
    vec3 albedo = material.albedo.rgb * texture(albedo_tex, in_uv).rgb;
    vec3 flux = albedo * frame.light_radiance[li].rgb * spot * omega;
    // Patch area; a grazing patch is capped at 20x its facing area.
    float area = omega * dist2 / max(cos_surface, 0.05);
    out_position = vec4(in_world, 1.0);
    out_normal = vec4(n, 0.0);
    out_flux = vec4(cos_surface > 0.0 ? flux : vec3(0.0), area);
}
