// Indirect irradiance from RSM pixel lights (thesis 3.3, Eq. 1-3). Shared by the gather,
// the fallback and the exact-model reference.
#include "frame.glsl"
#include "flux_sampling.glsl"

layout(set = 1, binding = BINDING_IND_GPOS) uniform sampler2D g_position;
layout(set = 1, binding = BINDING_IND_GNORMAL) uniform sampler2D g_normal;
// The RSM: every light's layers (one for a spot or directional light, the six cube faces
// for a point light; light_info[li].y on).
layout(set = 1, binding = BINDING_IND_RSM_POS) uniform sampler2DArray rsm_position;
layout(set = 1, binding = BINDING_IND_RSM_NORMAL) uniform sampler2DArray rsm_normal;
layout(set = 1, binding = BINDING_IND_RSM_FLUX) uniform sampler2DArray rsm_flux;
// Eq. 3 sample pattern: xy = r_max * xi1 * (sin 2 pi xi2, cos 2 pi xi2) in RSM uv units,
// z = the sample's weight (xi1^2 or xi1, with the disc normalization folded in).
layout(set = 1, binding = BINDING_IND_PATTERN, std430) readonly buffer Pattern {
    vec4 pattern[];
};
// --flux-samples: the texels flux_draw.comp drew this frame (shared.h, FLUX_VPLS).
layout(set = 1, binding = BINDING_IND_FLUX_VPLS, std430) readonly buffer FluxVpls {
    uint vpl_header[FLUX_VPL_HEADER];
    uint vpl[];
};

// Near field: texels with |x - x_p|^2 < NEAR_FIELD_K * A_p are summed as their footprint
// polygon (texel_footprint_irradiance) instead of as a point. Measured in tests/suite/indirect.rs
// (exact_model_is_independent_of_rsm_resolution, RSM 128 vs 512 over all geometry):
// k = 4, 16, 36 give 2.61, 2.55, 2.53 % (point form only: 4.99 %); 4 is the cheapest.
#define NEAR_FIELD_K 4.0
// The near texels are looked for within this many texels (in x and y) of the receiver's
// projection into each RSM layer. |x - x_p| < sqrt(k A_p) puts x_p within sqrt(k / cos)
// texels of it (cos: the patch's cosine to the light), so 2 covers k = 4 for cos = 1;
// near texels further away in the map (grazing patches) keep the point form.
#define NEAR_FIELD_WINDOW 2
// Guard for the footprint: every corner ray must meet the patch's plane at a cosine of at
// least this (the RSM's own grazing cap, rsm.frag), so the corners stay within 20x the
// centre's distance along the plane normal; otherwise the texel keeps the point form.
#define FOOTPRINT_MIN_COS 0.05

#ifdef COUNT_GUARDS
// Debug counters (the exact model only, indirect_exact.comp): how often a guard branch
// ran, so the test that provokes it can assert that it did (Indirect::guard_counts).
// Slots 0 and 1 are the fallback's (indirect_interpolate.comp, indirect_fallback.comp).
layout(set = 1, binding = BINDING_IND_COUNTERS, std430) buffer GuardCounters {
    uint guard_fallback_count;
    uint guard_fallback_invocations;
    uint footprint_grazing; // corner rays rejected by FOOTPRINT_MIN_COS
    uint background_worked;
};
#endif

// Guard: a receiver within this distance of an emitter's plane counts as on it (f32
// position noise: 1e-5 of its distance to the light or of its coordinates). A receiver on
// the emitter's own surface (its G-buffer normal ~1 degree off n_p) would otherwise see
// the footprint's winding sum jump to ~pi: when x is numerically in the plane and over the
// quad, every r_i x r_i+1 is parallel to n_p and the clipped polygon's angles sum to pi or
// 2 pi (E ~ Phi / (2A) instead of ~0; measured on the tall box's faces at RSM 512, 15.8 %
// rel. RMSE in exact_model_is_independent_of_rsm_resolution).
float plane_tolerance(vec3 x, int li) {
    vec3 ax = abs(x);
    return 1e-5 * max(length(x - frame.light_pos[li].xyz), max(ax.x, max(ax.y, ax.z)));
}

// One corner of the footprint (relative to x_p): where the ray from the light through the
// homogeneous point h meets the plane np.(y - l) = plane (the plane through x_p); l is
// light li's position. False where unusable.
bool footprint_corner(int li, vec4 h, vec3 l, vec3 xp, vec3 np, float plane, out vec3 y) {
    y = vec3(0.0);
    // Guard: w > 0 for every point strictly between the near and far planes (NDC depth
    // 0.5); w <= 0 would be a matrix that is not a light's projection.
    if (!(h.w > 0.0)) return false;
    vec3 dir = h.xyz / h.w - l;
    // A directional light: the corner's ray is parallel to light_dir and passes through
    // the corner's point h itself; the plane is then measured from that point.
    if (is_directional_light(li)) {
        plane = dot(np, xp - h.xyz / h.w);
        l = h.xyz / h.w;
        dir = frame.light_dir[li].xyz;
    }
    float nd = dot(np, dir);
    // Guard (FOOTPRINT_MIN_COS): the ray meets the plane in front of the light and not at a
    // grazing angle, so t = plane / nd is finite and at most 20x the centre's; this also
    // rejects |dir| = 0 and NaN.
    if (!(nd < 0.0 && -nd >= FOOTPRINT_MIN_COS * length(dir))) {
#ifdef COUNT_GUARDS
        if (nd < 0.0) atomicAdd(footprint_grazing, 1u);
#endif
        return false;
    }
    y = dir * (plane / nd) - (xp - l);
    return true;
}

// Sutherland-Hodgman step against the receiver's tangent plane for the edge a -> b
// (relative to x, signed heights sa, sb along n): appends a if it is in front, and the
// crossing point if the edge crosses.
void clip_edge(vec3 a, vec3 b, float sa, float sb, inout vec3 r[5], inout int m) {
    if (sa > 0.0) r[m++] = a;
    // Guard: the signs differ, so sa != sb and the division is finite.
    if ((sa > 0.0) != (sb > 0.0)) r[m++] = a + (b - a) * (sa / (sa - sb));
}

// One edge of Lambert's contour integral: gamma n.normalize(a x b).
float contour_edge(vec3 n, vec3 a, vec3 b) {
    vec3 c = cross(a, b);
    float cl = length(c);
    // Guard: coincident or collinear corners (a clipped corner on an existing one) span no
    // angle: the edge adds nothing (its gamma -> 0), instead of 0/0.
    if (!(cl > 0.0)) return 0.0;
    return atan(cl, dot(a, b)) * dot(n, c) / cl;
}

// Irradiance at x (normal n) from the RSM texel's footprint: the patch on the plane through
// x_p with normal n_p that the texel's four corner rays from the light cut out, emitting
// its flux Phi uniformly (exitance Phi / A, A = the quad's area). The quad is clipped to
// the receiver's side of its tangent plane (n.(y - x) > 0) and Lambert's contour formula
// gives the point-to-polygon form factor F = 1/(2 pi) |sum_i gamma_i n.normalize(r_i x
// r_i+1)| (r_i = corner i - x, gamma_i the angle between r_i and r_i+1; the absolute value
// takes care of the winding). Exact for a planar, uniformly emitting patch and bounded by
// Phi / A as x -> x_p (F <= 1). Returns false where the footprint is unusable (see the
// guards); the caller then sums the texel as a point.
// Written without loops: a first version with loops, evaluated per texel inside the exact
// model's texel loop, came out at half the expected sum (as if llvmpipe's per-invocation
// loop-iteration limit, NOTES-vulkan.md, had cut it short).
bool texel_footprint_irradiance(vec3 x, vec3 n, vec3 xp, vec3 np, vec4 flux, ivec3 texel,
                                out vec3 e) {
    e = vec3(0.0);
    int li = layer_light(texel.z);
    vec3 l = frame.light_pos[li].xyz;
    // x behind (or on, within plane_tolerance) the emitter's plane receives nothing; this
    // also keeps x off the polygon, so no corner below is at x. (near_field passes only
    // texels with x in front; kept for any other caller.)
    vec3 d = x - xp;
    if (!(dot(np, d) > plane_tolerance(x, li))) return true;
    float size = float(frame.counts.x);
    // Corner rays: the inverse view-projection is linear in NDC, so the corners' homogeneous
    // points are the centre's +- half a texel (1/N in NDC) along its first two columns.
    mat4 inv = frame.inv_face_view_proj[texel.z];
    vec2 ndc = (vec2(texel.xy) + 0.5) * (2.0 / size) - 1.0;
    vec4 hc = inv * vec4(ndc, 0.5, 1.0);
    vec4 hx = inv[0] * (1.0 / size);
    vec4 hy = inv[1] * (1.0 / size);
    // The plane: np.(y - l) = plane, negative (the RSM's normal faces the light).
    float plane = dot(np, xp - l);
    vec3 y0, y1, y2, y3;
    if (!(footprint_corner(li, hc - hx - hy, l, xp, np, plane, y0) &&
          footprint_corner(li, hc + hx - hy, l, xp, np, plane, y1) &&
          footprint_corner(li, hc + hx + hy, l, xp, np, plane, y2) &&
          footprint_corner(li, hc - hx + hy, l, xp, np, plane, y3)))
        return false;
    // Guard: a quad of zero area (degenerate matrix) has no exitance.
    float area = 0.5 * length(cross(y2 - y0, y3 - y1));
    if (!(area > 0.0)) return false;
    // Corners relative to x, clipped to the receiver's side (at most 5 corners).
    y0 -= d;
    y1 -= d;
    y2 -= d;
    y3 -= d;
    float s0 = dot(n, y0), s1 = dot(n, y1), s2 = dot(n, y2), s3 = dot(n, y3);
    vec3 r[5];
    int m = 0;
    clip_edge(y0, y1, s0, s1, r, m);
    clip_edge(y1, y2, s1, s2, r, m);
    clip_edge(y2, y3, s2, s3, r, m);
    clip_edge(y3, y0, s3, s0, r, m);
    if (m < 3) return true; // wholly behind the receiver
    float sum = contour_edge(n, r[0], r[1]) + contour_edge(n, r[1], r[2]);
    if (m == 3) {
        sum += contour_edge(n, r[2], r[0]);
    } else if (m == 4) {
        sum += contour_edge(n, r[2], r[3]) + contour_edge(n, r[3], r[0]);
    } else {
        sum += contour_edge(n, r[2], r[3]) + contour_edge(n, r[3], r[4]) +
               contour_edge(n, r[4], r[0]);
    }
    e = flux.rgb * (abs(sum) / (2.0 * PI * area));
    return true;
}

// Eq. 1 with the 1/pi of a diffuse pixel light, so the result is irradiance (W/m^2):
//   E_p = Phi_p max(0, n_p.(x - x_p)) max(0, n.(x_p - x)) / (pi |x - x_p|^4),
// for d = x - x_p, dd = |d|^2 > 0.
// Singularity guard: the pixel light stands for a patch of area A_p (flux.a), so the
// distance term is softened to |d|^2 (|d|^2 + A_p/pi): exact on the axis of a disc of
// that area, unchanged when |d|^2 >> A_p, and bounded by the patch's exitance Phi_p/A_p
// as x -> x_p (the cosine factors over |d|^2 are <= 1). A_p scales with the scene, so the
// guard does too. (Near texels are summed by near_field below instead.)
vec3 vpl_point(vec3 n, vec3 np, vec4 flux, vec3 d, float dd) {
    float cp = max(dot(np, d), 0.0);
    float cx = max(dot(n, -d), 0.0);
    return flux.rgb * (cp * cx / (PI * dd * (dd + flux.a * (1.0 / PI))));
}

// The texel of `layer` that x projects into, centre of its near-field window; far outside
// the map (no window) where x is behind the layer's light plane.
ivec2 near_centre(vec3 x, int layer) {
    float size = float(frame.counts.x);
    vec4 lp = frame.face_view_proj[layer] * vec4(x, 1.0);
    // Guard: x behind the layer's light plane (w <= 0) has no near texel in it (those
    // project with w > 0 next to x); the clamp keeps int() finite for w -> 0.
    if (!(lp.w > 0.0)) return ivec2(-8 * NEAR_FIELD_WINDOW);
    vec2 c = clamp((lp.xy / lp.w * 0.5 + 0.5) * size, vec2(-4.0 * NEAR_FIELD_WINDOW),
                   vec2(size + 4.0 * NEAR_FIELD_WINDOW));
    return ivec2(floor(c));
}

// A near texel: in the window around `centre`, x in front of its plane (beyond
// plane_tolerance: on-plane texels send ~0 either way) and |d|^2 < NEAR_FIELD_K A_p.
// Summed by near_field (as its footprint), skipped by the sums of vpl_irradiance, so every
// texel is counted once and every sum stays >= 0.
bool is_near(ivec3 texel, ivec2 centre, vec3 x, vec3 np, vec3 d, float dd, float area) {
    return dd < NEAR_FIELD_K * area && dot(np, d) > plane_tolerance(x, layer_light(texel.z)) &&
           all(lessThanEqual(abs(texel.xy - centre), ivec2(NEAR_FIELD_WINDOW)));
}

#include "indirect_visibility.glsl"
#include "indirect_resample.glsl"

// Per-pixel decorrelation of the Eq. 3 pattern (beyond the thesis;
// `--rotate`): pixel p uses the pattern rotated by 2 pi (k + 1/2) / 16 and each sample's
// xi1 moved within its stratum to (i + u_k) / n, k = the 4x4 Bayer index of p and u_k =
// ((11 k) mod 16 + 1/2) / 16 (11 is odd, so k -> 11 k mod 16 permutes the 16 cells). The
// offset scales by f = xi1' / xi1 and the weight by f (unbiased weights: the pattern's
// density is 1 / xi1) or f^2 (the thesis' xi1^2): frame.technique.x = that exponent, 0 =
// no rotation. Returns (sin, cos, shift, exponent) for pattern_sample.
vec4 pattern_rotation(ivec2 p) {
    const int bayer[16] = int[16](0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5);
    int k = bayer[(p.y & 3) * 4 + (p.x & 3)];
    float a = 2.0 * PI * (float(k) + 0.5) / 16.0;
    float u = (float((k * 11) & 15) + 0.5) / 16.0;
    // --accumulate: frame f turns the pattern on by f times the golden angle and moves the
    // jitter by f times the plastic number's 1 / rho (low-discrepancy in f), so that frames
    // average different patterns. f = 0 (accumulation off, or the first frame) adds exact
    // zeros: the image is bit-identical to a renderer without accumulation. f wraps at
    // 2^16 so float(f) * c keeps its fraction's precision.
    float f = float(GATHER_FRAME & 0xffffu);
    a += 2.0 * PI * fract(f * 0.38196601);
    u = fract(u + f * 0.75487767);
    return vec4(sin(a), cos(a), u - 0.5, float(frame.technique.x));
}

// Which Eq. 3 pattern a gather uses: (its first sample in `pattern`, its samples, the
// mid-field window W, 1 if that window is on). The low-res gather's, and the fallback's
// own (--fallback-samples; the same samples unless the counts differ,
// indirect::pattern_ranges; --fallback-window W).
uvec4 gather_pattern() {
    return uvec4(0u, frame.counts.z, 0u, 0u);
}
uvec4 fallback_pattern() {
    return frame.fallback;
}

// Sample i of pattern `pat` (gather_pattern), rotated and jittered by `rot`
// (pattern_rotation). xi1 = s.w = (i + 1/2) / count > 0, so f is finite; xi1' stays in its
// stratum (0, 1].
vec4 pattern_sample(uint i, uvec4 pat, vec4 rot) {
    uint count = pat.y;
    vec4 s = pattern[pat.x + i];
    if (!(rot.w > 0.5)) return s;
    float xi1 = s.w + rot.z / float(count);
    float f = xi1 / s.w;
    vec2 o = f * vec2(rot.y * s.x + rot.x * s.y, -rot.x * s.x + rot.y * s.y);
    return vec4(o, s.z * (rot.w > 1.5 ? f * f : f), xi1);
}

// An RSM texel as the receiver x sees it: its flux, position xp and normal np, d = x - xp
// and dd = |d|^2. False for the texels that contribute nothing: empty ones (no geometry,
// flux.a = 0; their position and normal are not read) and |d| = 0 exactly, so 0/0 never
// happens in the forms that divide by dd.
struct RsmTexel {
    vec4 flux;
    vec3 xp;
    vec3 np;
    vec3 d;
    float dd;
};
bool rsm_texel(vec3 x, ivec3 texel, out RsmTexel t) {
    t.flux = texelFetch(rsm_flux, texel, 0);
    if (!(t.flux.a > 0.0)) return false;
    t.xp = texelFetch(rsm_position, texel, 0).xyz;
    t.np = texelFetch(rsm_normal, texel, 0).xyz;
    t.d = x - t.xp;
    t.dd = dot(t.d, t.d);
    return t.dd > 0.0;
}

// Eq. 1 for one RSM texel, the point form, times the sample's weight w; 0 for a near
// texel (see is_near; `centre` = near_centre(x, texel.z)) and for the texels rsm_texel
// refuses. With --visibility-samples the sample goes to the reservoirs instead
// (indirect_resample.glsl) and adds 0 here; gather() adds their estimate.
vec3 vpl_irradiance(vec3 x, vec3 n, ivec3 texel, ivec2 centre, float w) {
    RsmTexel t;
    if (!rsm_texel(x, texel, t) || is_near(texel, centre, x, t.np, t.d, t.dd, t.flux.a))
        return vec3(0.0);
    vec3 e = w * vpl_point(n, t.np, t.flux, t.d, t.dd);
    // Visibility only where there is light to hide (llvmpipe runs the march for the whole
    // group either way, but skips it where no lane of the group has light from this texel).
    if (frame.counts.w != 0u && any(greaterThan(e, vec3(0.0)))) {
#ifdef RESAMPLED_VISIBILITY
        if (resample_candidate(e, w, texel, t.xp, layer_light(texel.z))) return vec3(0.0);
#endif
        e *= vpl_visibility(x, t.xp, layer_light(texel.z));
    }
    return e;
}

// A near texel's irradiance: its footprint's (texel_footprint_irradiance), or the point
// form where the footprint is unusable; 0 for every other texel (and those rsm_texel
// refuses).
vec3 near_irradiance(vec3 x, vec3 n, ivec3 texel, ivec2 centre) {
    RsmTexel t;
    if (!rsm_texel(x, texel, t) || !is_near(texel, centre, x, t.np, t.d, t.dd, t.flux.a))
        return vec3(0.0);
    vec3 e;
    if (texel_footprint_irradiance(x, n, t.xp, t.np, t.flux, texel, e)) return e;
    return vpl_point(n, t.np, t.flux, t.d, t.dd);
}

// Is `texel` near x (near_irradiance's tests without the footprint)? The normal is
// fetched only for a texel within the near distance (llvmpipe then skips that fetch for a
// group none of whose lanes is that close: most of them, at every layer of every light).
bool near_texel(vec3 x, ivec3 texel, ivec2 centre) {
    vec4 flux = texelFetch(rsm_flux, texel, 0);
    vec3 d = x - texelFetch(rsm_position, texel, 0).xyz;
    float dd = dot(d, d);
    if (!(flux.a > 0.0 && dd > 0.0 && dd < NEAR_FIELD_K * flux.a)) return false;
    return is_near(texel, centre, x, texelFetch(rsm_normal, texel, 0).xyz, d, dd, flux.a);
}

// The near-field term added to every sum of vpl_irradiance (exact model, gather,
// fallback): the near texels of the NEAR_FIELD_WINDOW window around x's projection into
// each layer, summed exactly. The footprint's cost is paid only here, and only per near
// texel: llvmpipe runs both sides of a branch for every lane (evaluating the footprint
// inside the per-texel sums made the exact model ~20x slower though few texels are near),
// but runs a loop only while some lane is still in it. So a first pass marks the near
// texels of the window in a bit mask, and the footprints loop over its set bits: no
// footprint at all where no lane of the group is near a crease.
#define NEAR_FIELD_SPAN (2 * NEAR_FIELD_WINDOW + 1)
#if NEAR_FIELD_SPAN * NEAR_FIELD_SPAN > 32
#error "the near-field window's mask has 32 bits"
#endif
vec3 near_field(vec3 x, vec3 n) {
    int size = int(frame.counts.x);
    int layers = int(frame.light_layers.x);
    vec3 e = vec3(0.0);
    for (int k = 0; k < layers; ++k) {
        ivec2 c = near_centre(x, k);
        ivec2 lo = max(c - NEAR_FIELD_WINDOW, ivec2(0));
        ivec2 hi = min(c + NEAR_FIELD_WINDOW, ivec2(size - 1));
        uint mask = 0u;
        for (int j = lo.y; j <= hi.y; ++j)
            for (int i = lo.x; i <= hi.x; ++i)
                if (near_texel(x, ivec3(i, j, k), c))
                    mask |= 1u << uint((j - c.y + NEAR_FIELD_WINDOW) * NEAR_FIELD_SPAN +
                                       (i - c.x + NEAR_FIELD_WINDOW));
        while (mask != 0u) {
            int b = findLSB(mask);
            mask &= mask - 1u;
            ivec2 t = c + ivec2(b % NEAR_FIELD_SPAN, b / NEAR_FIELD_SPAN) - NEAR_FIELD_WINDOW;
            e += near_irradiance(x, n, ivec3(t, k), c);
        }
    }
    return e;
}

// Eq. 2 approximated by the Eq. 3 pattern around the projection (s, t) of x into the
// RSM of light li (a spot or directional light: one layer); returns (s, t, its layer).
// Receivers outside the light's frustum (upper walls, the ceiling behind a downward spot)
// have no projection in the map; the thesis would give them no indirect light. We centre
// the pattern on the map's border texel nearest to them instead: clamped (s, t) in front
// of the light, and the border point in the direction of x around the light's axis behind
// it (lp.xy is that direction when lp.w <= 0).
vec3 rsm_coordinate(vec3 x, int li) {
    int first = light_first_layer(li);
    vec4 lp = frame.face_view_proj[first] * vec4(x, 1.0);
    vec2 st;
    if (lp.w > 0.0) {
        st = (lp.xy / lp.w) * 0.5 + 0.5;
    } else {
        vec2 d = lp.xy;
        st = 0.5 + 0.5 * d / max(max(abs(d.x), abs(d.y)), 1e-30);
    }
    return vec3(clamp(st, vec2(0.0), vec2(1.0)), float(first));
}

// Point light: the Eq. 3 pattern laid on the sphere of directions around u, the
// receiver's direction from the light, so it reaches every cube face. Azimuthal
// equidistant map: offset o (RSM uv units) -> the direction at angle rho = pi |o| from u,
// azimuth that of o; |o| = 1 is the antipode, so r_max = 1 covers the whole sphere.
// Each sample fetches the texel of the cube face its direction falls in, weighted by
// (solid angle the sample stands for) / (that texel's solid angle), so the estimate of
// the sum over all six faces stays unbiased: the pattern weight s.z is a uv area of
// s.z / N^2, the map's dOmega / dA_uv = pi^2 sin(rho) / rho, and the texel at face
// coordinates (a, b) spans (2/N)^2 / (1 + a^2 + b^2)^{3/2}; together
//   w = s.z (pi^2 / 4) (sin(rho) / rho) (1 + a^2 + b^2)^{3/2}.
vec3 gather_point(vec3 x, vec3 n, vec4 rot, uvec4 pat, int li) {
    vec3 l = frame.light_pos[li].xyz;
    int first = light_first_layer(li);
    vec3 u = x - l;
    float ul = length(u);
    // Guard: a receiver at the light has no direction; any will do (+x).
    u = ul > 0.0 ? u / ul : vec3(1.0, 0.0, 0.0);
    vec3 t1 = normalize(cross(abs(u.y) < 0.9 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0), u));
    vec3 t2 = cross(u, t1);
    int size = int(frame.counts.x);
    uint count = pat.y;
    vec3 e = vec3(0.0);
    for (uint i = 0u; i < count; ++i) {
        vec4 s = pattern_sample(i, pat, rot);
        float o = length(s.xy);
        float rho = PI * o;
        // Guard: offsets at or past the antipode (r_max > 1) are skipped: |o| = 1 already
        // covers the sphere, and sin(rho) < 0 beyond it. o = 0 is u itself (no 0/0).
        if (!(rho < PI)) continue;
        vec3 dir = o > 0.0 ? cos(rho) * u + sin(rho) * (s.x * t1 + s.y * t2) / o : u;
        float jac = o > 0.0 ? sin(rho) / rho : 1.0;
        int face = first + cube_face(dir);
        // w = dir's component along the face axis, its largest: >= |dir| / sqrt(3) > 0.
        vec4 lp = frame.face_view_proj[face] * vec4(l + dir, 1.0);
        ivec2 t = clamp(ivec2((lp.xy / lp.w * 0.5 + 0.5) * float(size)), ivec2(0),
                        ivec2(size - 1));
        vec2 ab = (vec2(t) + 0.5) * (2.0 / float(size)) - 1.0;
        float q = 1.0 + dot(ab, ab);
        float w = s.z * (PI * PI / 4.0) * jac * q * sqrt(q);
        e += vpl_irradiance(x, n, ivec3(t, face), near_centre(x, face), w);
    }
    return e + near_field(x, n);
}

// Flux importance sampling combined with the Eq. 3 disc (beyond the thesis;
// --flux-samples M, flux_pyramid.comp, flux_draw.comp). The target is the exact model's sum over every
// RSM texel, S = sum_p f_p (f_p = vpl_irradiance of texel p), written as an integral over
// the map's parameter domain D: the uv square of a spot's map, or the six cube faces'
// (a, b) squares of a point light / wide spot. With c texels per unit area of D (N^2 in
// uv, (N/2)^2 in (a, b)), S = integral of c f(y) dy. Two techniques sample D:
// - the disc (n_d = --samples of them): density p_d(y) over D, from the pattern's 1 / (2 pi
//   r r_max) in its offset plane (with the azimuthal map's Jacobian on the sphere);
// - the flux (n_f = M): texel p with probability w_p / W (texel_weight, W = their sum)
//   and a uniform point in it, p_f(y) = c w_p / W.
// Every sample y of either adds c f(y) / (n_d p_d(y) + n_f p_f(y)) (the balance heuristic),
// an unbiased estimate of S wherever f != 0 implies p_f > 0 (f_p needs flux, so it does):
// texels outside the disc, outside a spot's frustum or on cube faces far from the receiver
// converge to the exact model as M grows, and the disc keeps the near texels. With M = 0
// the disc's weight is the pattern's unbiased one (Weights::Unbiased, which this needs).
// Written with a = 1 / p_d: c a / (n_d + n_f p_f a), which is 0, not 0 / 0, at the disc's
// centre (a = 0).

// A receiver's flux samples: M consecutive ones of the FLUX_VPLS drawn, one of the
// FLUX_VPLS / M blocks (an aligned block of the Sobol-ordered list is stratified over the
// flux, flux_draw.comp; a strided subset is not: its radical inverses share their leading
// bits), and a sub-texel point per sample, both from the pixel's seed.

// The seed's low 4 bits are the pixel's 4x4 Bayer index (as pattern_rotation's): where
// there are at least 16 blocks, the 16 pixels of a 4x4 tile take 16 consecutive blocks,
// whose union is again an aligned block of the list (with M a power of two, a net of 16 M
// points), so the 3x3 denoise of the low-res samples averages complementary subsets; the
// group of 16 is picked by a hash of the pixel and the frame.
uint flux_seed(ivec2 pixel) {
    const uint bayer[16] = uint[16](0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5);
    uint h = pcg_hash(uint(pixel.x >> 2) * 73856093u ^ uint(pixel.y >> 2) * 19349663u ^
                      GATHER_FRAME * 83492791u);
    return (h << 4) | bayer[(pixel.y & 3) * 4 + (pixel.x & 3)];
}

// Flux sample j: its texel (x, y, layer) and a point in it (texel units, in (0, 1)^2).
ivec3 flux_texel(uint seed, uint j, out vec2 jitter) {
    uint m = frame.flux.x;
    uint blocks = uint(FLUX_VPLS) / m;
    uint block = blocks >= 16u ? ((seed >> 4) % (blocks >> 4)) * 16u + (seed & 15u)
                               : (seed >> 4) % blocks;
    uint packed = vpl[block * m + j];
    uint h = pcg_hash(seed + j * 2654435761u);
    jitter = (vec2(uvec2(h & 0xffffu, h >> 16)) + 0.5) * (1.0 / 65536.0);
    return ivec3(packed & 0xfffu, (packed >> 12) & 0xfffu, packed >> 24);
}

// p_f / c of a texel: w_p / W (inv_total = 1 / W, 0 without flux).
float flux_probability(ivec3 texel, float inv_total) {
    return texel_weight(texelFetch(rsm_flux, texel, 0)) * inv_total;
}

// 1 / W; 0 (and no flux samples) when the RSM holds no flux (flux_draw.comp's guard).
float flux_inv_total() {
    float total = uintBitsToFloat(vpl_header[0]);
    return total > 0.0 ? 1.0 / total : 0.0;
}

// Spot light (one layer): D = the uv square, c = N^2.
vec3 gather_spot_mis(vec3 x, vec3 n, ivec2 pixel, vec4 rot, uvec4 pat, int li) {
    vec3 sc = rsm_coordinate(x, li);
    vec2 st = sc.xy;
    int first = int(sc.z);
    int size = int(frame.counts.x);
    float c = float(size) * float(size);
    float r_max = frame.misc.w;
    uint nd = pat.y;
    float inv_total = flux_inv_total();
    uint nf = inv_total > 0.0 ? frame.flux.x : 0u;
    ivec2 centre = near_centre(x, first);
    vec3 e = vec3(0.0);
    for (uint i = 0u; i < nd; ++i) {
        vec4 s = pattern_sample(i, pat, rot);
        vec2 uv = st + s.xy;
        if (any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, vec2(1.0)))) continue;
        ivec3 t = ivec3(ivec2(uv * float(size)), first);
        float a = 2.0 * PI * length(s.xy) * r_max;
        float pf = c * flux_probability(t, inv_total);
        e += vpl_irradiance(x, n, t, centre, c * a / (float(nd) + float(nf) * pf * a));
    }
    uint seed = flux_seed(pixel);
    for (uint j = 0u; j < nf; ++j) {
        vec2 jitter;
        ivec3 t = flux_texel(seed, j, jitter);
        float pf = c * flux_probability(t, inv_total);
        // Guard: a drawn texel has weight > 0 (the descent enters no zero node); a stale
        // or rounded one that has not is skipped rather than divided by.
        if (!(pf > 0.0)) continue;
        float r = length((vec2(t.xy) + jitter) / float(size) - st);
        float a = 2.0 * PI * r * r_max;
        float wgt = r < r_max ? c * a / (float(nd) + float(nf) * pf * a) : c / (float(nf) * pf);
        e += vpl_irradiance(x, n, t, centre, wgt);
    }
    return e + near_field(x, n);
}

// Point light or wide spot (six layers): D = the cube faces' (a, b) squares, c = (N/2)^2.
// The disc's density there: 1 / (2 pi |o| r_max) in its offset plane, times dA_o / dOmega
// = rho / (pi^2 sin rho) (gather_point's map), times dOmega / dA_ab = (1 + a^2 + b^2)^-3/2.
vec3 gather_point_mis(vec3 x, vec3 n, ivec2 pixel, vec4 rot, uvec4 pat, int li) {
    vec3 l = frame.light_pos[li].xyz;
    int first = light_first_layer(li);
    vec3 u = x - l;
    float ul = length(u);
    u = ul > 0.0 ? u / ul : vec3(1.0, 0.0, 0.0); // guard as in gather_point
    vec3 t1 = normalize(cross(abs(u.y) < 0.9 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0), u));
    vec3 t2 = cross(u, t1);
    int size = int(frame.counts.x);
    float c = 0.25 * float(size) * float(size);
    float r_max = frame.misc.w;
    uint nd = pat.y;
    float inv_total = flux_inv_total();
    uint nf = inv_total > 0.0 ? frame.flux.x : 0u;
    vec3 e = vec3(0.0);
    for (uint i = 0u; i < nd; ++i) {
        vec4 s = pattern_sample(i, pat, rot);
        float o = length(s.xy);
        float rho = PI * o;
        if (!(rho < PI)) continue; // as in gather_point
        vec3 dir = o > 0.0 ? cos(rho) * u + sin(rho) * (s.x * t1 + s.y * t2) / o : u;
        float jac = o > 0.0 ? sin(rho) / rho : 1.0;
        int face = first + cube_face(dir);
        vec4 lp = frame.face_view_proj[face] * vec4(l + dir, 1.0);
        vec2 ab = lp.xy / lp.w;
        ivec2 tx = clamp(ivec2((ab * 0.5 + 0.5) * float(size)), ivec2(0), ivec2(size - 1));
        ivec3 t = ivec3(tx, face);
        float q = 1.0 + dot(ab, ab);
        float a = 2.0 * PI * o * r_max * PI * PI * jac * q * sqrt(q);
        float pf = c * flux_probability(t, inv_total);
        e += vpl_irradiance(x, n, t, near_centre(x, face),
                            c * a / (float(nd) + float(nf) * pf * a));
    }
    uint seed = flux_seed(pixel);
    for (uint j = 0u; j < nf; ++j) {
        vec2 jitter;
        ivec3 t = flux_texel(seed, j, jitter);
        float pf = c * flux_probability(t, inv_total);
        if (!(pf > 0.0)) continue; // guard as in gather_spot_mis
        vec2 ab = (vec2(t.xy) + jitter) * (2.0 / float(size)) - 1.0;
        vec4 h = frame.inv_face_view_proj[t.z] * vec4(ab, 0.5, 1.0);
        vec3 dir = normalize(h.xyz / h.w - l);
        // Guard: the clamp keeps acos in its domain (|dir . u| can round past 1).
        float rho = acos(clamp(dot(dir, u), -1.0, 1.0));
        float o = rho / PI;
        float q = 1.0 + dot(ab, ab);
        float wgt = c / (float(nf) * pf);
        if (o < r_max && rho < PI) {
            float jac = rho > 0.0 ? sin(rho) / rho : 1.0;
            float a = 2.0 * PI * o * r_max * PI * PI * jac * q * sqrt(q);
            wgt = c * a / (float(nd) + float(nf) * pf * a);
        }
        e += vpl_irradiance(x, n, t, near_centre(x, t.z), wgt);
    }
    return e + near_field(x, n);
}

// The Eq. 3 disc of light li as the flux samples see it (--flux-samples): for the point
// (texel t, sub-texel `jitter`) of a drawn texel, false where the disc around the
// receiver x does not reach it (beyond r_max of x's projection; on the sphere of a point
// light or wide spot, beyond the angle pi r_max from x's direction), else true with a =
// 1 / p_d there (the disc's inverse density in the map's parameter domain, as in
// gather_spot_mis and gather_point_mis).
bool light_disc_reaches(int li, vec3 x, ivec3 t, vec2 jitter, out float a) {
    a = 0.0;
    int size = int(frame.counts.x);
    float r_max = frame.misc.w;
    if (light_uses_cube(li)) {
        vec3 l = frame.light_pos[li].xyz;
        vec3 u = x - l;
        float ul = length(u);
        u = ul > 0.0 ? u / ul : vec3(1.0, 0.0, 0.0); // guard as in gather_point
        vec2 ab = (vec2(t.xy) + jitter) * (2.0 / float(size)) - 1.0;
        vec4 h = frame.inv_face_view_proj[t.z] * vec4(ab, 0.5, 1.0);
        vec3 dir = normalize(h.xyz / h.w - l);
        float rho = acos(clamp(dot(dir, u), -1.0, 1.0)); // guard: acos's domain
        float o = rho / PI;
        if (!(o < r_max && rho < PI)) return false;
        float jac = rho > 0.0 ? sin(rho) / rho : 1.0;
        float q = 1.0 + dot(ab, ab);
        a = 2.0 * PI * o * r_max * PI * PI * jac * q * sqrt(q);
        return true;
    }
    vec2 st = rsm_coordinate(x, li).xy;
    float r = length((vec2(t.xy) + jitter) / float(size) - st);
    if (!(r < r_max)) return false;
    a = 2.0 * PI * r * r_max;
    return true;
}

// --flux-combine outside: the flux samples' estimate of the texels the disc of their
// light does not reach (light_disc_reaches): a sample inside the disc adds 0 (dropped
// before any work), one outside f_p W / (M w_p). Added to the disc's own estimate, which
// is then exactly the one without flux samples. With r_max >= 1 on the sphere the disc
// covers everything and every flux sample is dropped.
vec3 flux_outside(vec3 x, vec3 n, ivec2 pixel) {
    float inv_total = flux_inv_total();
    if (!(inv_total > 0.0)) return vec3(0.0);
    uint nf = frame.flux.x;
    uint seed = flux_seed(pixel);
    vec3 e = vec3(0.0);
    for (uint j = 0u; j < nf; ++j) {
        vec2 jitter;
        ivec3 t = flux_texel(seed, j, jitter);
        float p = flux_probability(t, inv_total);
        if (!(p > 0.0)) continue; // guard as in gather_spot_mis
        float a;
        if (light_disc_reaches(layer_light(t.z), x, t, jitter, a)) continue;
        e += vpl_irradiance(x, n, t, near_centre(x, t.z), 1.0 / (float(nf) * p));
    }
    return e;
}

// The thesis' gather (Eq. 3 around the receiver's projection) and the near field, for
// light li (the scene's one light).
vec3 gather_disc(vec3 x, vec3 n, vec4 rot, uvec4 pat, int li) {
    if (light_uses_cube(li)) return gather_point(x, n, rot, pat, li); // a point light or a wide spot
    vec3 c = rsm_coordinate(x, li);
    vec2 st = c.xy;
    int layer = int(c.z);
    int size = int(frame.counts.x);
    uint count = pat.y;
    ivec2 centre = near_centre(x, layer);
    // --fallback-window W (beyond the thesis; the fallback's gathers): the (2W + 1)^2 texels
    // around x's projection are summed exactly (as points; the near field's footprints as
    // always) and the pattern's samples that fall among them are skipped, so the pattern
    // estimates only the texels outside the window and the sum stays unbiased. At creases
    // these mid-field pixel lights, a few texels off, have the largest 1/|x - x_p|^4
    // weights, and a handful of samples carry them (docs/results.md, run G). w = -1: off.
    // Guards: the window is clamped to the map; a centre far outside the map (x behind the
    // light, near_centre) has an empty window and skips no sample. The window's texels are
    // summed whether or not the disc of radius r_max reaches them (it does whenever
    // W < r_max N: always at the default r_max = 1). Only here, the spot's single map:
    // gather_point (cube faces), the MIS gathers (--flux-samples) and several lights
    // (gather_lights) take no window.
    int w = pat.w != 0u ? int(pat.z) : -1;
    vec3 e = vec3(0.0);
    for (uint i = 0u; i < count; ++i) {
        vec4 s = pattern_sample(i, pat, rot);
        vec2 uv = st + s.xy;
        if (any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, vec2(1.0)))) continue;
        ivec2 t = ivec2(uv * float(size));
        if (all(lessThanEqual(abs(t - centre), ivec2(w)))) continue;
        e += vpl_irradiance(x, n, ivec3(t, layer), centre, s.z);
    }
    if (w >= 0) {
        ivec2 lo = max(centre - w, ivec2(0));
        ivec2 hi = min(centre + w, ivec2(size - 1));
        for (int j = lo.y; j <= hi.y; ++j)
            for (int i = lo.x; i <= hi.x; ++i)
                e += vpl_irradiance(x, n, ivec3(i, j, layer), centre, 1.0);
    }
    return e + near_field(x, n);
}

// Sample s (pattern_sample) of light li's Eq. 3 disc for the receiver x: its texel t, the
// weight w of the plain disc estimate (gather_disc; gather_point's on the sphere of
// directions) and a = 1 / p_d, the disc's inverse density (gather_spot_mis,
// gather_point_mis). False where the sample falls outside the map (a spot or sun) or past
// the antipode (cube faces).
bool light_disc_sample(int li, vec3 x, vec4 s, out ivec3 t, out float w, out float a) {
    t = ivec3(0);
    w = 0.0;
    a = 0.0;
    int size = int(frame.counts.x);
    float r_max = frame.misc.w;
    int first = light_first_layer(li);
    if (light_uses_cube(li)) {
        vec3 l = frame.light_pos[li].xyz;
        vec3 u = x - l;
        float ul = length(u);
        u = ul > 0.0 ? u / ul : vec3(1.0, 0.0, 0.0); // guard as in gather_point
        vec3 t1 = normalize(cross(abs(u.y) < 0.9 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0), u));
        vec3 t2 = cross(u, t1);
        float o = length(s.xy);
        float rho = PI * o;
        if (!(rho < PI)) return false; // as in gather_point
        vec3 dir = o > 0.0 ? cos(rho) * u + sin(rho) * (s.x * t1 + s.y * t2) / o : u;
        float jac = o > 0.0 ? sin(rho) / rho : 1.0;
        int face = first + cube_face(dir);
        vec4 lp = frame.face_view_proj[face] * vec4(l + dir, 1.0);
        vec2 ab = lp.xy / lp.w;
        t = ivec3(clamp(ivec2((ab * 0.5 + 0.5) * float(size)), ivec2(0), ivec2(size - 1)), face);
        float q = 1.0 + dot(ab, ab);
        w = s.z * (PI * PI / 4.0) * jac * q * sqrt(q);
        a = 2.0 * PI * o * r_max * PI * PI * jac * q * sqrt(q);
        return true;
    }
    vec2 uv = rsm_coordinate(x, li).xy + s.xy;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, vec2(1.0)))) return false;
    t = ivec3(ivec2(uv * float(size)), first);
    w = s.z;
    a = 2.0 * PI * length(s.xy) * r_max;
    return true;
}

// Texels per unit area of light li's parameter domain (c of the MIS gathers): N^2 in a
// map's uv square, (N / 2)^2 in a cube face's (a, b) square.
float light_domain_density(int li) {
    float size = float(frame.counts.x);
    return (light_uses_cube(li) ? 0.25 : 1.0) * size * size;
}

// Light k's share of the RSM's flux, P_k = Phi_k / Phi (the flux pyramid's per-light
// totals, FLUX_VPL_HEADER; inv_total = 1 / Phi).
float light_share(int k, float inv_total) {
    return uintBitsToFloat(vpl_header[4 + k]) * inv_total;
}

// The light of a sample with uniform u in [0, 1): along the lights' cumulative shares,
// skipping lights without flux; p = its share. Guard: rounding that leaves u past the
// last boundary picks the last light with flux; -1 (p = 0) only when no light has any.
int pick_light(float u, float inv_total, out float p) {
    int pick = -1;
    p = 0.0;
    float acc = 0.0;
    for (int k = 0; k < light_count(); ++k) {
        float w = light_share(k, inv_total);
        if (!(w > 0.0)) continue;
        pick = k;
        p = w;
        acc += w;
        if (u < acc) break;
    }
    return pick;
}

// Several lights (beyond the thesis, which has one): ONE gather of pat.y Eq. 3 samples
// for all of them, not one per light. Sample i goes to light k with probability P_k =
// Phi_k / Phi, the lights' shares of the RSM's flux (pick_light), picked by u_i = fract(h +
// (i + 1/2) g) (h the pixel's hash, g = 0.618..., the golden ratio's fraction: a pixel's
// samples are split among the lights close to their shares, and over pixels each
// sample's light has exactly the distribution P), and is light k's own disc sample
// (light_disc_sample) weighted by 1 / P_k; its expectation over h is the sum of the
// lights' one-light estimates. With --flux-samples and the balance heuristic, light k's
// disc has density n_d P_k p_d,k and the flux samples span every light's layers:
//   c a / (n_d P_k + n_f p_f a). The near field (near_field) covers every light's layers.
// --fallback-window is not applied (gather_disc's one map only).
vec3 gather_lights(vec3 x, vec3 n, ivec2 pixel, vec4 rot, uvec4 pat) {
    float inv_total = flux_inv_total();
    // Guard: no light has flux (all cleared or black): no pixel light anywhere.
    if (!(inv_total > 0.0)) return near_field(x, n);
    bool balance = frame.flux.x > 0u && frame.flux.y == FLUX_COMBINE_BALANCE;
    uint nd = pat.y;
    uint nf = balance ? frame.flux.x : 0u;
    uint h = pcg_hash(uint(pixel.x) * 73856093u ^ uint(pixel.y) * 19349663u ^
                      GATHER_FRAME * 83492791u);
    float h01 = float(h >> 8) * (1.0 / 16777216.0);
    vec3 e = vec3(0.0);
    for (uint i = 0u; i < nd; ++i) {
        float p;
        int li = pick_light(fract(h01 + (float(i) + 0.5) * 0.61803399), inv_total, p);
        if (li < 0) continue;
        vec4 s = pattern_sample(i, pat, rot);
        ivec3 t;
        float w, a;
        if (!light_disc_sample(li, x, s, t, w, a)) continue;
        float wgt = w / p;
        if (balance) {
            float c = light_domain_density(li);
            float pf = c * flux_probability(t, inv_total);
            wgt = c * a / (float(nd) * p + float(nf) * pf * a);
        }
        e += vpl_irradiance(x, n, t, near_centre(x, t.z), wgt);
    }
    if (balance) {
        uint seed = flux_seed(pixel);
        for (uint j = 0u; j < nf; ++j) {
            vec2 jitter;
            ivec3 t = flux_texel(seed, j, jitter);
            float pt = flux_probability(t, inv_total);
            if (!(pt > 0.0)) continue; // guard as in gather_spot_mis
            int li = layer_light(t.z);
            float c = light_domain_density(li);
            float pf = c * pt;
            float a;
            float wgt = c / (float(nf) * pf);
            if (light_disc_reaches(li, x, t, jitter, a))
                wgt = c * a / (float(nd) * light_share(li, inv_total) + float(nf) * pf * a);
            e += vpl_irradiance(x, n, t, near_centre(x, t.z), wgt);
        }
    } else if (frame.flux.x > 0u) {
        e += flux_outside(x, n, pixel);
    }
    return e + near_field(x, n);
}

// `pixel` picks the pattern's rotation (pattern_rotation; unused without --rotate), the
// flux samples (--flux-samples, --flux-combine) and, with several lights, the lights of
// the samples (gather_lights); `pat` the Eq. 3 pattern (gather_pattern or
// fallback_pattern).
vec3 gather_samples(vec3 x, vec3 n, ivec2 pixel, uvec4 pat) {
    vec4 rot = pattern_rotation(pixel);
    if (light_count() > 1) return gather_lights(x, n, pixel, rot, pat);
    if (frame.flux.x > 0u && frame.flux.y == FLUX_COMBINE_BALANCE) {
        return light_uses_cube(0) ? gather_point_mis(x, n, pixel, rot, pat, 0)
                                  : gather_spot_mis(x, n, pixel, rot, pat, 0);
    }
    vec3 e = gather_disc(x, n, rot, pat, 0);
    if (frame.flux.x > 0u) e += flux_outside(x, n, pixel);
    return e;
}

// The gather: its samples' sum, with --visibility-samples the resampled estimate of
// their shadowed part added (indirect_resample.glsl).
vec3 gather(vec3 x, vec3 n, ivec2 pixel, uvec4 pat) {
#ifdef RESAMPLED_VISIBILITY
    resample_begin(x, pixel);
    vec3 e = gather_samples(x, n, pixel, pat);
    return e + resample_end();
#else
    return gather_samples(x, n, pixel, pat);
#endif
}
