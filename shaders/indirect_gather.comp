#version 450
#extension GL_GOOGLE_include_directive : require
// One-light scenes run this stage compiled with ONE_LIGHT (frame.glsl, light_count).
// variant: ONE_LIGHT
// variant: RESAMPLED_VISIBILITY
// variant: ONE_LIGHT RESAMPLED_VISIBILITY
// variant: RESAMPLED_VISIBILITY KEPT_RESERVOIRS
// variant: ONE_LIGHT RESAMPLED_VISIBILITY KEPT_RESERVOIRS
// Indirect gather (thesis 3.3) on a grid of one sample per `scale` x `scale` pixels
// (thesis 3.4: "compute the indirect illumination for a low-resolution camera view").
// Sample (i, j) shades the G-buffer pixel at the centre of its block (lowres_pixel).
#include "indirect_common.glsl"
// --reservoir-history (indirect_reservoirs.glsl): the kept reservoirs and what the previous
// frame's pixels saw (the temporal history's geometry). Declared in every variant, so that
// the variants share one interface; only the KEPT_RESERVOIRS ones use them (the reuse's
// code in every resampled variant made lavapipe's cold compile pass the fence timeout).
layout(std430, set = 1, binding = BINDING_IND_RESERVOIRS) buffer KeptReservoirs {
    uvec2 kept_reservoirs[];
};
layout(set = 1, binding = BINDING_IND_HGEOM, rgba16ui) uniform readonly uimage2D hgeom;
#ifdef KEPT_RESERVOIRS
#include "indirect_reservoirs.glsl"
#endif
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = BINDING_IND_OUT, rgba32f) uniform writeonly image2D out_e;

// The gather of low-res sample q; with --reservoir-history its reservoirs are kept for
// the next frame and take in the last frame's (indirect_reservoirs.glsl).
vec3 gather_lowres(vec4 x, vec3 n, ivec2 q, int scale, ivec2 size) {
#ifdef KEPT_RESERVOIRS
    ivec2 low = imageSize(out_e);
    resample_begin(x.xyz, q);
    vec3 e = gather_samples(x.xyz, n, q, gather_pattern());
    reservoir_reuse(x.xyz, n, frame.interp.z * x.w, q, low, scale, size);
    e += resample_end();
    reservoir_store(q, low);
    return e;
#else
    return gather(x.xyz, n, q, gather_pattern());
#endif
}

void main() {
    ivec2 q = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(q, imageSize(out_e)))) return;
    int scale = int(frame.counts.y);
    ivec2 size = ivec2(frame.screen.xy);
    ivec2 p = lowres_pixel(q, scale, size);
    vec4 nrm = texelFetch(g_normal, p, 0);
    bool bg = nrm.w < 0.5;
    if (bg && skip_background()) {
        imageStore(out_e, q, vec4(0.0)); // no geometry: unusable for interpolation
        return;
    }
    vec4 x = texelFetch(g_position, p, 0);
    vec3 e = gather_lowres(x, bg ? vec3(0.0, 0.0, 1.0) : nrm.xyz, q, scale, size);
    // Measurement mode computes the background too and discards it.
    imageStore(out_e, q, bg ? vec4(0.0) : vec4(e, 1.0));
}
