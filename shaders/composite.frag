#version 450
#extension GL_GOOGLE_include_directive : require
// Composite (thesis 1.2): final = direct + albedo/pi * E_indirect * AO + albedo * ambient * AO
// (--ao-on ambient: the first AO factor is dropped)
// (E_indirect is irradiance, so albedo/pi turns it into reflected radiance), written as linear HDR
// and, through an sRGB attachment, as the display image: exposure, then the tone mapping
// (frame.modes.y = TONEMAP_*; none = clamp), then the sRGB encode of the attachment.
// The HDR target is never tone mapped (it is what the measurements use).
// With --view, one intermediate buffer is written instead: the HDR target gets its raw
// values (AO in [0,1], normals in [-1,1], distance to the camera, world position), the
// display target a visualization of them.
#include "frame.glsl"
layout(set = 1, binding = BINDING_DIRECT) uniform sampler2D direct_tex;
layout(set = 1, binding = BINDING_COMPOSITE_ALBEDO) uniform sampler2D albedo_tex;
layout(set = 1, binding = BINDING_COMPOSITE_AO) uniform sampler2D ao_tex;
layout(set = 1, binding = BINDING_COMPOSITE_AO_RAW) uniform sampler2D ao_raw_tex;
layout(set = 1, binding = BINDING_COMPOSITE_NORMAL) uniform sampler2D normal_tex;
layout(set = 1, binding = BINDING_COMPOSITE_POSITION) uniform sampler2D position_tex;
layout(set = 1, binding = BINDING_COMPOSITE_INDIRECT) uniform sampler2D indirect_tex;
layout(set = 1, binding = BINDING_COMPOSITE_LOWRES) uniform sampler2D lowres_tex;
// RSM layers: one (spot light) or the six cube faces (point light).
layout(set = 1, binding = BINDING_COMPOSITE_RSM_POS) uniform sampler2DArray rsm_pos_tex;
layout(set = 1, binding = BINDING_COMPOSITE_RSM_NORMAL) uniform sampler2DArray rsm_normal_tex;
layout(set = 1, binding = BINDING_COMPOSITE_RSM_FLUX) uniform sampler2DArray rsm_flux_tex;
layout(location = 0) out vec4 out_hdr;
layout(location = 1) out vec4 out_ldr;

// The display curve on exposed linear radiance; bounce::output::Tonemap::apply is its host copy.
vec3 tonemap(vec3 x) {
    int mode = int(frame.modes.y);
    x = max(x, vec3(0.0));
    if (mode == TONEMAP_REINHARD) {
        return x / (1.0 + x);
    } else if (mode == TONEMAP_ACES) {
        // Narkowicz 2015, "ACES Filmic Tone Mapping Curve".
        return (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14);
    }
    return x;
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    int mode = int(frame.modes.x);
    bool ao_on = frame.switches.y != 0u;
    vec3 albedo = texelFetch(albedo_tex, p, 0).rgb;
    float ao = ao_on ? texelFetch(ao_tex, p, 0).r : 1.0;
    vec3 hdr;
    vec3 ldr;
    if (mode == VIEW_DIRECT) {
        hdr = texelFetch(direct_tex, p, 0).rgb;
        ldr = tonemap(hdr * frame.ambient.a);
    } else if (mode == VIEW_AO) {
        hdr = vec3(ao);
        ldr = hdr;
    } else if (mode == VIEW_AO_RAW) {
        hdr = vec3(ao_on ? texelFetch(ao_raw_tex, p, 0).r : 1.0);
        ldr = hdr;
    } else if (mode == VIEW_NORMAL) {
        hdr = texelFetch(normal_tex, p, 0).xyz;
        ldr = hdr * 0.5 + 0.5;
    } else if (mode == VIEW_DEPTH) {
        hdr = vec3(texelFetch(position_tex, p, 0).w);
        ldr = hdr / frame.misc.x;
    } else if (mode == VIEW_ALBEDO) {
        hdr = albedo;
        ldr = hdr;
    } else if (mode == VIEW_POSITION) {
        hdr = texelFetch(position_tex, p, 0).xyz;
        vec3 extent = max(frame.bounds_max.xyz - frame.bounds_min.xyz, vec3(1e-30));
        ldr = (hdr - frame.bounds_min.xyz) / extent;
    } else if (mode == VIEW_RSM_FLUX || mode == VIEW_RSM_NORMAL || mode == VIEW_RSM_POSITION) {
        // The first light's RSM stretched over the image (nearest texel). A point light's
        // six faces are shown as a 3 x 2 atlas: +X -X +Y in the top row, -Y +Z -Z below.
        ivec3 size = textureSize(rsm_flux_tex, 0);
        ivec2 rs = size.xy;
        ivec3 t;
        if (light_uses_cube(0)) {
            vec2 a = (vec2(p) + 0.5) * frame.screen.zw * vec2(3.0, 2.0);
            ivec2 cell = min(ivec2(a), ivec2(2, 1));
            ivec2 local = min(ivec2((a - vec2(cell)) * vec2(rs)), rs - 1);
            t = ivec3(local, cell.y * 3 + cell.x);
        } else {
            t = ivec3(min(ivec2((vec2(p) + 0.5) * frame.screen.zw * vec2(rs)), rs - 1), 0);
        }
        if (mode == VIEW_RSM_FLUX) {
            hdr = texelFetch(rsm_flux_tex, t, 0).rgb;
            // Normalized for display by the brightest possible texel flux scale.
            ldr = hdr / max(frame.light_radiance[0].rgb * frame.spot_cos[0].w * frame.spot_cos[0].w, vec3(1e-30));
        } else if (mode == VIEW_RSM_NORMAL) {
            hdr = texelFetch(rsm_normal_tex, t, 0).xyz;
            ldr = hdr * 0.5 + 0.5;
        } else {
            hdr = texelFetch(rsm_pos_tex, t, 0).xyz;
            vec3 extent = max(frame.bounds_max.xyz - frame.bounds_min.xyz, vec3(1e-30));
            ldr = (hdr - frame.bounds_min.xyz) / extent;
        }
    } else if (mode == VIEW_INDIRECT_LOWRES) {
        ivec2 ls = textureSize(lowres_tex, 0);
        ivec2 t = min(p / int(frame.counts.y), ls - 1);
        hdr = texelFetch(lowres_tex, t, 0).rgb;
        ldr = tonemap(hdr * frame.ambient.a);
    } else if (mode == VIEW_INDIRECT) {
        hdr = texelFetch(indirect_tex, p, 0).rgb;
        ldr = tonemap(hdr * frame.ambient.a);
    } else if (mode == VIEW_FALLBACK_MASK) {
        // 1: the fallback gathered here; HISTORY_FILLED (--fallback-history): the pixel
        // took its history instead (grey).
        float a = texelFetch(indirect_tex, p, 0).a;
        hdr = vec3(a > 1.5 ? 0.5 : a);
        ldr = hdr;
    } else {
        vec3 indirect = frame.switches.w != 0u ? texelFetch(indirect_tex, p, 0).rgb : vec3(0.0);
        // frame.technique.y: AO on the indirect term too (the thesis, 1) or on the
        // ambient term only (0; bounce::passes::composite::AoTerm).
        float ao_indirect = frame.technique.y != 0u ? ao : 1.0;
        hdr = texelFetch(direct_tex, p, 0).rgb
            + albedo * (indirect * (frame.interp.w / PI) * ao_indirect + frame.ambient.rgb * ao);
        ldr = tonemap(hdr * frame.ambient.a);
    }
    out_hdr = vec4(hdr, 1.0);
    out_ldr = vec4(clamp(ldr, 0.0, 1.0), 1.0);
}
