// Indirect irradiance from RSM pixel lights (thesis 3.3, Eq. 1-3). Shared by the gather,
// the fallback and the exact-model reference.
#include "frame.glsl"

layout(set = 1, binding = BINDING_IND_GPOS) uniform sampler2D g_position;
layout(set = 1, binding = BINDING_IND_GNORMAL) uniform sampler2D g_normal;
// The RSM: one layer for a spot light, the six cube faces for a point light.
layout(set = 1, binding = BINDING_IND_RSM_POS) uniform sampler2DArray rsm_position;
layout(set = 1, binding = BINDING_IND_RSM_NORMAL) uniform sampler2DArray rsm_normal;
layout(set = 1, binding = BINDING_IND_RSM_FLUX) uniform sampler2DArray rsm_flux;
// Eq. 3 sample pattern: xy = r_max * xi1 * (sin 2 pi xi2, cos 2 pi xi2) in RSM uv units,
// z = the sample's weight (xi1^2 or xi1, with the disc normalization folded in).
layout(set = 1, binding = BINDING_IND_PATTERN, std430) readonly buffer Pattern {
    vec4 pattern[];
};

// Eq. 1 with the 1/pi of a diffuse pixel light, so the result is irradiance (W/m^2):
//   E_p = Phi_p max(0, n_p.(x - x_p)) max(0, n.(x_p - x)) / (pi |x - x_p|^4).
// Singularity guard: the pixel light stands for a patch of area A_p (flux.a), so the
// distance term is softened to |d|^2 (|d|^2 + A_p/pi): exact on the axis of a disc of
// that area, unchanged when |d|^2 >> A_p, and bounded by the patch's exitance Phi_p/A_p
// as x -> x_p (the cosine factors over |d|^2 are <= 1). |d| = 0 exactly and empty texels
// (no geometry, flux.a = 0) contribute nothing, so 0/0 never happens; A_p scales with the
// scene, so the guard does too.
vec3 vpl_irradiance(vec3 x, vec3 n, ivec3 texel) {
    vec4 flux = texelFetch(rsm_flux, texel, 0);
    if (!(flux.a > 0.0)) return vec3(0.0);
    vec3 xp = texelFetch(rsm_position, texel, 0).xyz;
    vec3 np = texelFetch(rsm_normal, texel, 0).xyz;
    vec3 d = x - xp;
    float dd = dot(d, d);
    if (!(dd > 0.0)) return vec3(0.0);
    float cp = max(dot(np, d), 0.0);
    float cx = max(dot(n, -d), 0.0);
    return flux.rgb * (cp * cx / (PI * dd * (dd + flux.a * (1.0 / PI))));
}

// Eq. 2 approximated by the Eq. 3 pattern around the projection (s, t) of x into the RSM;
// returns (s, t, layer).
// Spot light: receivers outside the light's frustum (upper walls, the ceiling behind a
// downward spot) have no projection in the map; the thesis would give them no indirect
// light. We centre the pattern on the map's border texel nearest to them instead: clamped
// (s, t) in front of the light, and the border point in the direction of x around the
// light's axis behind it (lp.xy is that direction when lp.w <= 0).
// Point light: every receiver projects into the cube face of its major axis (the face
// that sees it); the pattern is centred there and stays in that face. Limitation: samples
// that fall outside the face are skipped like samples outside a spot light's map, so the
// pixel lights just across a cube edge (on the neighbouring face) are never gathered,
// however near they are (cost measured against the exact model in tests/point_light.rs).
vec3 rsm_coordinate(vec3 x) {
    if (is_point_light()) {
        int face = cube_face(x - frame.light_pos.xyz);
        vec4 lp = frame.face_view_proj[face] * vec4(x, 1.0);
        // Guard: lp.w (the distance along the face axis) is 0 only for a receiver at the
        // light position itself, which has no direction: use the face's centre.
        vec2 st = lp.w > 0.0 ? (lp.xy / lp.w) * 0.5 + 0.5 : vec2(0.5);
        return vec3(clamp(st, vec2(0.0), vec2(1.0)), float(face));
    }
    vec4 lp = frame.light_view_proj * vec4(x, 1.0);
    vec2 st;
    if (lp.w > 0.0) {
        st = (lp.xy / lp.w) * 0.5 + 0.5;
    } else {
        vec2 d = lp.xy;
        st = 0.5 + 0.5 * d / max(max(abs(d.x), abs(d.y)), 1e-30);
    }
    return vec3(clamp(st, vec2(0.0), vec2(1.0)), 0.0);
}

vec3 gather(vec3 x, vec3 n) {
    vec3 c = rsm_coordinate(x);
    vec2 st = c.xy;
    int layer = int(c.z);
    int size = int(frame.indirect.z);
    uint count = uint(frame.indirect.w);
    vec3 e = vec3(0.0);
    for (uint i = 0u; i < count; ++i) {
        vec4 s = pattern[i];
        vec2 uv = st + s.xy;
        if (any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, vec2(1.0)))) continue;
        e += s.z * vpl_irradiance(x, n, ivec3(ivec2(uv * float(size)), layer));
    }
    return e;
}
