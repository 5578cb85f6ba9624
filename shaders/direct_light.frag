#version 450
#extension GL_GOOGLE_include_directive : require
// Direct light from the spot or point light: Lambert, spot cone falloff, shadow map with PCF.
// Runs as subpass 1 of the deferred render pass, reading the G-buffer as input attachments.
//
// The shadow map is a 2D array: one layer for a spot light, the six cube faces (+X -X +Y
// -Y +Z -Z) for a point light. A point-light lookup picks the face by the major axis of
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

float shadow_visibility(vec4 lp, vec3 x, vec3 n) {
    if (frame.shadow.z < 0.5) return 1.0;
    // Normal-offset bias: move the lookup point along the normal by a few shadow-map texels
    // (the texel's world size grows linearly with the distance to the light). The offset is
    // linear, so it is applied to the G-buffer's light-space position directly. The shadow
    // pass adds a slope-scaled rasterizer bias on top.
    float dist = distance(x, frame.light_pos.xyz);
    vec3 offset = n * (frame.spot_cos.z * frame.spot_cos.w * dist);
    bool point = is_point_light();
    float layer = 0.0;
    if (point) {
        // Seam guard: the face is chosen from the offset lookup point itself, not from x,
        // so the point always projects into the face it is compared against. (Chosen from
        // x, the offset carries points next to a cube edge outside that face, and the
        // spot's "outside the frustum = unlit" rule turned them black: a dark line along
        // every cube edge; tests/point_light.rs no_seams_at_cube_face_edges.)
        vec3 xo = x + offset;
        int face = cube_face(xo - frame.light_pos.xyz);
        lp = frame.face_view_proj[face] * vec4(xo, 1.0);
        layer = float(face);
    } else {
        lp += frame.light_view_proj * vec4(offset, 0.0);
    }
    // Behind the light or outside its frustum: the spot cone is inside the shadow frustum,
    // so these points get no light anyway. (Point light: lp.w is the distance along the
    // face axis, > 0 unless the lookup point is the light position itself.)
    if (lp.w <= 0.0) return 0.0;
    vec3 ndc = lp.xyz / lp.w;
    vec2 uv = ndc.xy * 0.5 + 0.5;
    if (point) {
        // Inside the face by construction; rounding can leave it a hair outside, which
        // must not count as unlit. (PCF taps past the face's border clamp to its edge.)
        uv = clamp(uv, vec2(0.0), vec2(1.0));
    } else if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) {
        return 0.0;
    }
    float texel = frame.shadow.y;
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
    vec4 lp = subpassLoad(in_lightpos);

    vec3 to_light = frame.light_pos.xyz - x;
    // Guard: a receiver at the light position has no direction; d2 is clamped away from 0.
    float d2 = max(dot(to_light, to_light), 1e-20);
    vec3 l = to_light * inversesqrt(d2);
    float n_dot_l = dot(n, l);
    if (n_dot_l <= 0.0) {
        out_direct = vec4(0.0);
        return;
    }
    float spot = 1.0; // a point light has the same intensity in every direction
    if (!is_point_light()) {
        float cos_axis = dot(-l, frame.light_dir.xyz);
        // Linear falloff in angle between inner and outer cone (as Mitsuba's spot emitter).
        float ang = acos(clamp(cos_axis, -1.0, 1.0));
        float inner = acos(frame.spot_cos.x), outer = acos(frame.spot_cos.y);
        spot = clamp((outer - ang) / max(outer - inner, 1e-6), 0.0, 1.0);
        if (spot <= 0.0) {
            out_direct = vec4(0.0);
            return;
        }
    }
    float vis = shadow_visibility(lp, x, n);
    vec3 irradiance = frame.light_radiance.rgb * spot * n_dot_l / d2;
    out_direct = bg ? vec4(0.0) : vec4(albedo / PI * irradiance * vis, 1.0);
}
