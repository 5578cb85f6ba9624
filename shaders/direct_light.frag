#version 450
#extension GL_GOOGLE_include_directive : require
// Direct light from the spot light: Lambert, spot cone falloff, shadow map with PCF.
// Runs as subpass 1 of the deferred render pass, reading the G-buffer as input attachments.
#include "frame.glsl"
layout(set = 1, binding = BINDING_SHADOW_MAP) uniform sampler2DShadow shadow_map;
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
    lp += frame.light_view_proj * vec4(offset, 0.0);
    // Behind the light or outside its frustum: the spot cone is inside the shadow frustum,
    // so these points get no light anyway.
    if (lp.w <= 0.0) return 0.0;
    vec3 ndc = lp.xyz / lp.w;
    vec2 uv = ndc.xy * 0.5 + 0.5;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) return 0.0;
    float texel = frame.shadow.y;
    float sum = 0.0;
    for (int y = -PCF_RADIUS; y <= PCF_RADIUS; ++y)
        for (int x = -PCF_RADIUS; x <= PCF_RADIUS; ++x)
            sum += texture(shadow_map, vec3(uv + vec2(x, y) * texel, ndc.z));
    float taps = float((2 * PCF_RADIUS + 1) * (2 * PCF_RADIUS + 1));
    return sum / taps;
}

void main() {
    vec4 nrm = subpassLoad(in_normal);
    if (nrm.w < 0.5) { // background
        out_direct = vec4(0.0);
        return;
    }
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
    float cos_axis = dot(-l, frame.light_dir.xyz);
    // Linear falloff in angle between inner and outer cone (as Mitsuba's spot emitter).
    float ang = acos(clamp(cos_axis, -1.0, 1.0));
    float inner = acos(frame.spot_cos.x), outer = acos(frame.spot_cos.y);
    float spot = clamp((outer - ang) / max(outer - inner, 1e-6), 0.0, 1.0);
    if (spot <= 0.0) {
        out_direct = vec4(0.0);
        return;
    }
    float vis = shadow_visibility(lp, x, n);
    vec3 irradiance = frame.light_radiance.rgb * spot * n_dot_l / d2;
    out_direct = vec4(albedo / PI * irradiance * vis, 1.0);
}
