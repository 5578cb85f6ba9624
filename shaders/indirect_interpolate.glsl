// Screen-space interpolation (thesis 3.4): every full-resolution pixel takes the four
// surrounding low-resolution samples, keeps those whose world position is near (within
// `interp.x` low-res spacings of this pixel's footprint) and whose normal is similar
// (cosine >= interp.y), and renormalizes the bilinear weights over the kept ones.
// Pixels with no usable sample are appended to a compacted list for the fallback gather;
// their alpha is 1 in the output (the fallback mask). With the hierarchical fallback
// (indirect_hier.glsl) they also claim their block (HIER_BLOCK0) for the first level.
//
// HISTORY_FILL (indirect_interpolate_history.comp, --fallback-history R with --accumulate):
// a failed pixel whose temporal history is valid (the previous frame saw the same surface
// there, the history averages at least HISTORY_FILL_MATURE of the frames --accumulate
// does, and the light's change drops at most HISTORY_FILL_MAX_DROP of it) takes that
// history instead of a fallback gather, except in every R-th frame (staggered by a hash of
// the pixel), when it gathers to refresh its mean. Its alpha is then HISTORY_FILLED, which
// indirect_temporal.comp reads as "no new frame here: keep the history".
#include "frame.glsl"
#include "indirect_hier.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = BINDING_IND_GPOS) uniform sampler2D g_position;
layout(set = 1, binding = BINDING_IND_GNORMAL) uniform sampler2D g_normal;
layout(set = 1, binding = BINDING_IND_LOWRES) uniform sampler2D lowres;
layout(set = 1, binding = BINDING_IND_OUT, rgba32f) uniform writeonly image2D out_e;
layout(set = 1, binding = BINDING_IND_LIST, std430) writeonly buffer List { uint list[]; };
layout(set = 1, binding = BINDING_IND_COUNTERS, std430) buffer Counters {
    uint fallback_count;
    uint fallback_invocations;
    uint footprint_grazing; // the exact model's (indirect_common.glsl, COUNT_GUARDS)
    uint background_worked; // background pixels interpolated (--no-background-skip)
};
layout(push_constant) uniform Params {
    uint mode; // FALLBACK_MODE_GATHER or FALLBACK_MODE_HIER
} pc;

#ifdef HISTORY_FILL
// The temporal history's read half (as indirect_temporal.comp reads it this frame) and
// the temporal gradient (a 1x1 zero stand-in without it).
layout(set = 2, binding = BINDING_FILL_HIST_IN, rgba16f) uniform readonly image2D hist_in;
layout(set = 2, binding = BINDING_FILL_HGEOM, rgba16ui) uniform readonly uimage2D hgeom;
layout(set = 2, binding = BINDING_FILL_GRADIENT, rgba32f) uniform readonly image2D gradient;
#include "temporal_history.glsl"

// Whether failed pixel p (at x, normal n) takes its history this frame.
bool history_fills(ivec2 p, vec4 x, vec3 n, ivec2 size) {
    uint refresh = frame.history.z;
    if (refresh == 0u) return false;
    ivec2 q;
    if (!history_pixel(x, n, size, q)) return false;
    // A young history (fewer frames than --accumulate averages) still gathers every frame,
    // so that a still view converges as fast as without the fill (its first N frames are
    // those of R = 0); a full one keeps a mean of about N gathers over R N frames.
    float mature = max(1.0, HISTORY_FILL_MATURE * float(frame.temporal.y));
    if (imageLoad(hist_in, q).a < mature || history_drop(q) > HISTORY_FILL_MAX_DROP) return false;
    // Every R-th frame the pixel gathers: its phase is a hash of its block of the
    // hierarchical fallback's first level (HIER_BLOCK0), so that a block's failed pixels
    // refresh in the same frame and share that frame's block gather.
    ivec2 b = p / HIER_BLOCK0;
    uint phase = pcg_hash(uint(b.y) * uint(size.x) + uint(b.x));
    return (phase + frame.temporal.x) % refresh != 0u;
}
#endif

// --interp-test plane: a pixel whose accepted samples carry less than this share of its
// bilinear weight lies nearer to rejected samples (another surface: a crease, an edge)
// than to accepted ones; irradiance changes fastest there (a concave crease darkens within
// a low-res spacing), so it goes to the fallback instead of being extrapolated.
#define PLANE_MIN_WEIGHT 0.5

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = ivec2(frame.screen.xy);
    if (any(greaterThanEqual(p, size))) return;
    vec4 nrm = texelFetch(g_normal, p, 0);
    bool bg = nrm.w < 0.5;
    if (bg && skip_background()) {
        imageStore(out_e, p, vec4(0.0));
        return;
    }
    // Measurement mode (--no-background-skip): a stand-in surface, result discarded below;
    // counted, so tests can see that the work was done.
    if (bg) atomicAdd(background_worked, 1u);
    nrm = bg ? vec4(0.0, 0.0, 1.0, 1.0) : nrm;
    vec3 x = texelFetch(g_position, p, 0).xyz;
    vec3 n = nrm.xyz;
    int scale = int(frame.counts.y);
    ivec2 lsize = textureSize(lowres, 0);
    vec2 f = lowres_coord(p, scale);
    ivec2 i0 = ivec2(floor(f));
    vec2 t = f - vec2(i0);
    // World size of one low-res spacing at this pixel: footprint grows with distance.
    float spacing = float(scale) * frame.interp.z * distance(x, frame.camera_pos.xyz);
    float max_dist = frame.interp.x * spacing;
    vec3 sum = vec3(0.0);
    float wsum = 0.0;
    for (int k = 0; k < 4; ++k) {
        ivec2 o = ivec2(k & 1, k >> 1);
        ivec2 q = clamp(i0 + o, ivec2(0), lsize - 1);
        vec4 e = texelFetch(lowres, q, 0);
        if (e.a < 0.5) continue;
        ivec2 sp = lowres_pixel(q, scale, size);
        vec3 xs = texelFetch(g_position, sp, 0).xyz;
        vec3 ns = texelFetch(g_normal, sp, 0).xyz;
        // --interp-test plane (frame.technique.z = 1; beyond the thesis): the spacing
        // grows as 1 / cos of the angle between the surface and the view ray (a pixel's
        // footprint on a wall seen at a grazing angle is that much longer), and a sample
        // must also lie on this pixel's tangent plane (within max_dist / 2 along n). The
        // thesis' test (distance, 0) assumes surfaces face the camera and leaves one
        // column (or row) of samples per pixel on grazing walls: streaks.
        // Guard: cos >= 0.25 bounds the widened threshold to 4x.
        bool far = distance(xs, x) > max_dist;
        if (frame.technique.z != 0u) {
            float c = abs(dot(n, normalize(frame.camera_pos.xyz - x)));
            far = abs(dot(n, xs - x)) > 0.5 * max_dist ||
                  distance(xs, x) > max_dist / max(c, 0.25);
        }
        if (far || dot(ns, n) < frame.interp.y) continue;
        // Bilinear weight, kept strictly positive so an accepted sample always counts.
        float w = max((o.x == 1 ? t.x : 1.0 - t.x) * (o.y == 1 ? t.y : 1.0 - t.y), 1e-4);
        sum += w * e.rgb;
        wsum += w;
    }
    if (bg) {
        imageStore(out_e, p, vec4(0.0)); // never a fallback pixel
    } else if (wsum > (frame.technique.z != 0u ? PLANE_MIN_WEIGHT : 0.0)) {
        imageStore(out_e, p, vec4(sum / wsum, 0.0));
    }
#ifdef HISTORY_FILL
    else if (history_fills(p, texelFetch(g_position, p, 0), n, size)) {
        imageStore(out_e, p, vec4(0.0, 0.0, 0.0, HISTORY_FILLED));
    }
#endif
    else {
        uint slot = atomicAdd(fallback_count, 1u);
        list[slot] = uint(p.y) * uint(size.x) + uint(p.x);
        if (pc.mode == FALLBACK_MODE_HIER) hier_claim(0, p);
        imageStore(out_e, p, vec4(0.0, 0.0, 0.0, 1.0));
    }
}
