#version 450
#extension GL_GOOGLE_include_directive : require
// One-light scenes run this stage compiled with ONE_LIGHT (frame.glsl, light_count).
// variant: ONE_LIGHT
// Direct light from the scene's lights (spot, point or directional; their sum): Lambert,
// spot cone falloff, shadow map with PCF.
// Runs as subpass 1 of the deferred render pass, reading the G-buffer as input attachments.
//
// The shadow map is a 2D array, each light's layers consecutive (light_info[li].y on): one
// layer for a spot light, the six cube faces (+X -X +Y -Y +Z -Z) for a point light or a spot wider than WIDE_SPOT_DEG (--wide-spot cube,
// which keeps its cone falloff below). A cube lookup picks the face by the major axis of
// the (normal-offset) lookup point's direction from the light and projects it with that
// face's matrix — the very matrix the face was rendered with — so the same PCF code serves
// both kinds. (A samplerCubeShadow over a cube view would filter seamlessly across face
// edges, but needs the reference depth recomputed from the major-axis distance and the
// faces oriented by Vulkan's cube-map table; here the PCF taps at a face's border clamp to
// its edge texels instead, an error of at most one texel's direction.)
#include "frame.glsl"
layout(set = 1, binding = BINDING_SHADOW_MAP) uniform sampler2DArrayShadow shadow_map;
layout(input_attachment_index = 0, set = 1, binding = BINDING_IN_NORMAL) uniform subpassInput in_normal;
layout(input_attachment_index = 1, set = 1, binding = BINDING_IN_ALBEDO) uniform subpassInput in_albedo;
layout(input_attachment_index = 2, set = 1, binding = BINDING_IN_POSITION) uniform subpassInput in_position;
layout(input_attachment_index = 3, set = 1, binding = BINDING_IN_LIGHTPOS) uniform subpassInput in_lightpos;
layout(location = 0) out vec4 out_direct; // linear outgoing radiance

// Shadow bias from the texel footprint (normal offset; the shadow pass adds the
// rasterizer's constant and slope-scaled bias, rsm.rs DEPTH_BIAS, on top).
// The map stores the axial depth z = a.(p - l) (a = the map's axis: the spot axis, or the
// axis of the cube face the receiver lies in) of the surface seen through each texel
// centre; a texel at the receiver is s = z t wide across the ray (t = spot_cos.w, the
// texel size at axial distance 1: 2 tan(h) / N, cube faces 2 / N; z = d cos(alpha), d =
// |x - l|, alpha the ray's angle to a). Lift the lookup point y = x + delta n (n the
// receiver's normal, r the unit ray from the light, cos(theta) = -n.r): to first order, a
// tap whose texel centre lies a lateral distance s from y's ray sees the receiver's own
// plane at the axial depth z(y) + delta cos(alpha) / cos(theta) + v.g, v the lateral
// offset and g = a + cos(alpha) n / cos(theta) (g is perpendicular to r). No tap within K
// texels sees the receiver in front of y (acne) when delta cos(alpha) / cos(theta) >=
// K s |g|, i.e.
//     delta = K t d |cos(theta) a + cos(alpha) n|,
// K = spot_cos.z (Settings::shadow_normal_offset: PCF_RADIUS + 1 texels, the farthest
// texel centre a bilinear PCF tap reads). It vanishes on a surface facing the map's axis
// (n = -a: constant depth), is K t d sin(theta) on the axis, and at most 2 K t d at
// grazing light. tests/suite/wide_spot.rs grazing_floor_has_no_acne provokes it.
// lp: x in light li's (non-cube) map's clip space (the first light's from the G-buffer).
float shadow_visibility(int li, vec4 lp, vec3 x, vec3 n) {
    if (frame.switches.x == 0u) return 1.0;
    bool cube = light_uses_cube(li);
    int first = light_first_layer(li);
    vec3 lx = x - frame.light_pos[li].xyz;
    float d = length(lx);
    // Guard: a receiver at the light has no ray; any unit vector will do (main() gives it
    // no light anyway: n.l = 0).
    vec3 r = d > 0.0 ? lx / d : -n;
    // A directional light: every ray is light_dir, and a texel is t wide everywhere
    // (d = 1 in the offset below).
    if (is_directional_light(li)) {
        r = frame.light_dir[li].xyz;
        d = 1.0;
    }
    vec3 axis = cube ? cube_face_axis(cube_face(lx)) : frame.light_dir[li].xyz;
    float cos_alpha = max(dot(axis, r), 0.0);
    float cos_theta = max(dot(n, -r), 0.0);
    float delta = frame.spot_cos[0].z * frame.spot_cos[li].w * d * length(cos_theta * axis + cos_alpha * n);
    vec3 offset = n * delta;
    float layer = float(first);
    if (cube) {
        // Seam guard: the face is chosen from the offset lookup point itself, not from x,
        // so the point always projects into the face it is compared against. (Chosen from
        // x, the offset carries points next to a cube edge outside that face, and the
        // spot's "outside the frustum = unlit" rule turned them black: a dark line along
        // every cube edge; tests/suite/point_light.rs no_seams_at_cube_face_edges.)
        vec3 xo = x + offset;
        int face = first + cube_face(xo - frame.light_pos[li].xyz);
        lp = frame.face_view_proj[face] * vec4(xo, 1.0);
        layer = float(face);
    } else {
        lp += frame.face_view_proj[first] * vec4(offset, 0.0);
    }
    // Behind the light or outside its frustum: the spot cone is inside the shadow frustum,
    // so these points get no light anyway. (Cube faces: lp.w is the distance along the
    // face axis, > 0 unless the lookup point is the light position itself.)
    if (lp.w <= 0.0) return 0.0;
    vec3 ndc = lp.xyz / lp.w;
    vec2 uv = ndc.xy * 0.5 + 0.5;
    if (cube) {
        // Inside the face by construction; rounding can leave it a hair outside, which
        // must not count as unlit. (PCF taps past the face's border clamp to its edge.)
        uv = clamp(uv, vec2(0.0), vec2(1.0));
    } else if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) {
        return 0.0;
    }
    float texel = frame.misc.z;
    float sum = 0.0;
    for (int y = -PCF_RADIUS; y <= PCF_RADIUS; ++y)
        for (int x = -PCF_RADIUS; x <= PCF_RADIUS; ++x)
            sum += texture(shadow_map, vec4(uv + vec2(x, y) * texel, layer, ndc.z));
    float taps = float((2 * PCF_RADIUS + 1) * (2 * PCF_RADIUS + 1));
    return sum / taps;
}

void main() {
    vec4 nrm = subpassLoad(in_normal);
    bool bg = nrm.w < 0.5;
    if (bg && skip_background()) {
        out_direct = vec4(0.0);
        return;
    }
    // Measurement mode (--no-background-skip): a stand-in surface, result discarded below.
    nrm = bg ? vec4(0.0, 1.0, 0.0, 1.0) : nrm;
    vec3 n = nrm.xyz;
    vec3 albedo = subpassLoad(in_albedo).rgb;
    vec3 x = subpassLoad(in_position).xyz;
    vec4 lp0 = subpassLoad(in_lightpos);

    vec3 radiance = vec3(0.0);
    for (int li = 0; li < light_count(); ++li) {
        vec3 to_light = frame.light_pos[li].xyz - x;
        // Guard: a receiver at the light position has no direction; d2 is clamped away
        // from 0.
        float d2 = max(dot(to_light, to_light), 1e-20);
        vec3 l = to_light * inversesqrt(d2);
        // A directional light: light_radiance is the irradiance on a facing surface.
        if (is_directional_light(li)) {
            l = -frame.light_dir[li].xyz;
            d2 = 1.0;
        }
        float n_dot_l = dot(n, l);
        if (n_dot_l <= 0.0) continue;
        float spot = 1.0; // a point light has the same intensity in every direction
        if (frame.light_info[li].x == LIGHT_SPOT) {
            float cos_axis = dot(-l, frame.light_dir[li].xyz);
            // Linear falloff in angle between inner and outer cone (as Mitsuba's spot
            // emitter).
            float ang = acos(clamp(cos_axis, -1.0, 1.0));
            float inner = acos(frame.spot_cos[li].x), outer = acos(frame.spot_cos[li].y);
            spot = clamp((outer - ang) / max(outer - inner, 1e-6), 0.0, 1.0);
            if (spot <= 0.0) continue;
        }
        // The first light's light-space position is the G-buffer's (thesis 3.1); the
        // others' are computed here.
        vec4 lp = li == 0 ? lp0 : frame.face_view_proj[light_first_layer(li)] * vec4(x, 1.0);
        float vis = shadow_visibility(li, lp, x, n);
        vec3 irradiance = frame.light_radiance[li].rgb * spot * n_dot_l / d2;
        radiance += albedo / PI * irradiance * vis;
    }
    out_direct = bg ? vec4(0.0) : vec4(radiance, 1.0);
}
