// The temporal history as a pass other than the accumulation reads it (indirect_temporal.comp
// and, with --fallback-history, indirect_interpolate.comp): which previous pixel holds a
// point's history, and how much of it the light's change drops. The includer declares
// hgeom (what the previous frame's pixels saw: history_geometry.glsl) and gradient (the
// temporal gradient per stratum, indirect_gradient.comp).
#ifndef BOUNCE_TEMPORAL_HISTORY_GLSL
#define BOUNCE_TEMPORAL_HISTORY_GLSL
#include "history_geometry.glsl"

// The previous frame's pixel q that saw this point x (xyz; w = distance to the camera)
// with normal n on the same surface: see TEMPORAL_* in shared.h. False without history
// (a renderer's first frame), outside the previous view and where q saw another surface.
bool history_pixel(vec4 x, vec3 n, ivec2 size, out ivec2 q) {
    q = ivec2(0);
    if (frame.temporal.z == 0u) return false;
    vec4 c = prev_view_proj() * vec4(x.xyz, 1.0);
    vec2 uv = c.xy / max(c.w, 1e-30) * 0.5 + 0.5;
    // Guard: a point behind (or at) the previous camera has no previous pixel.
    bool inside = c.w > 0.0 && all(greaterThanEqual(uv, vec2(0.0))) &&
                  all(lessThan(uv, vec2(1.0)));
    q = clamp(ivec2(uv * vec2(size)), ivec2(0), size - 1);
    vec3 hp, hn;
    bool seen = history_geometry(q, size, hp, hn);
    // One pixel's footprint at this point (x.w = distance to the camera).
    float footprint = frame.interp.z * x.w;
    vec3 d = hp - x.xyz;
    return inside && seen && abs(dot(d, n)) <= TEMPORAL_PLANE_TOL * footprint &&
           dot(d, d) <= (TEMPORAL_DIST_TOL * footprint) * (TEMPORAL_DIST_TOL * footprint) &&
           dot(hn, n) >= TEMPORAL_NORMAL_COS;
}

// The share of the history to drop at previous pixel q: the light's relative change of the
// irradiance over the strata around q's (|sum of changes| over the sum of maxima, so that
// one dark stratum cannot blow it up, and the RSM's resampling noise cancels: shared.h),
// times GRADIENT_GAIN, in [0, 1]; 0 without gradients.
float history_drop(ivec2 q) {
    int strata = int(frame.history.x);
    if (strata == 0) return 0.0;
    ivec2 t = q / (int(frame.counts.y) * strata);
    ivec2 last = imageSize(gradient) - 1;
    vec2 sum = vec2(0.0);
    for (int dy = -GRADIENT_RADIUS; dy <= GRADIENT_RADIUS; dy++)
        for (int dx = -GRADIENT_RADIUS; dx <= GRADIENT_RADIUS; dx++)
            sum += imageLoad(gradient, clamp(t + ivec2(dx, dy), ivec2(0), last)).xy;
    // Guard: no light before or after anywhere around (max 0), as in every frame of a
    // still light (the gradient writes 0s), is no change, never 0/0 (whose clamp GLSL
    // leaves undefined; lavapipe happens to return 0). Provoked by
    // temporal::a_still_light_leaves_the_gradient_at_zero.
    return sum.y > 0.0 ? clamp(GRADIENT_GAIN * abs(sum.x) / sum.y, 0.0, 1.0) : 0.0;
}

#endif
