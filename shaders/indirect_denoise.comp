#version 450
#extension GL_GOOGLE_include_directive : require
// Joint bilateral denoise of the low-resolution indirect samples (beyond the thesis;
// `--denoise`), between the gather and the interpolation. With --rotate each
// sample of a 4x4 block sees a different rotation of the Eq. 3 pattern, so their noise
// is decorrelated; this filter averages the (2 DENOISE_RADIUS + 1)^2 neighbours that lie
// on the same surface: weight = Gaussian in low-res samples (sigma DENOISE_SIGMA)
// x normal term max(0, n.n')^8 x plane term exp(-(n.(x' - x) / spacing)^2 / 2 sigma_p^2),
// spacing = the world size of one low-res spacing at x (as in the interpolation).
// Guards: samples without geometry (alpha 0) are neither used nor written other than as
// they are; the centre always weighs 1, so the sum never vanishes.
#include "frame.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = BINDING_IND_GPOS) uniform sampler2D g_position;
layout(set = 1, binding = BINDING_IND_GNORMAL) uniform sampler2D g_normal;
layout(set = 1, binding = BINDING_IND_LOWRES) uniform sampler2D lowres;
layout(set = 1, binding = BINDING_IND_OUT, rgba32f) uniform writeonly image2D out_e;

// Off-plane distance, in low-res spacings, at which a neighbour's weight falls to e^-1/2.
#define PLANE_SIGMA 0.25

void main() {
    ivec2 q = ivec2(gl_GlobalInvocationID.xy);
    ivec2 lsize = textureSize(lowres, 0);
    if (any(greaterThanEqual(q, lsize))) return;
    vec4 c = texelFetch(lowres, q, 0);
    if (c.a < 0.5) {
        imageStore(out_e, q, c);
        return;
    }
    int scale = int(frame.counts.y);
    ivec2 size = ivec2(frame.screen.xy);
    ivec2 sp = lowres_pixel(q, scale, size);
    vec3 x = texelFetch(g_position, sp, 0).xyz;
    vec3 n = texelFetch(g_normal, sp, 0).xyz;
    float spacing = float(scale) * frame.interp.z * distance(x, frame.camera_pos.xyz);
    // Guard: a receiver at the camera (spacing 0) keeps only its own sample.
    float inv_plane = spacing > 0.0 ? 1.0 / (PLANE_SIGMA * spacing) : 0.0;
    float sigma = DENOISE_SIGMA;
    vec3 sum = c.rgb;
    float wsum = 1.0;
    for (int j = -DENOISE_RADIUS; j <= DENOISE_RADIUS; ++j) {
        for (int i = -DENOISE_RADIUS; i <= DENOISE_RADIUS; ++i) {
            ivec2 o = q + ivec2(i, j);
            if ((i == 0 && j == 0) || any(lessThan(o, ivec2(0))) || any(greaterThanEqual(o, lsize)))
                continue;
            vec4 e = texelFetch(lowres, o, 0);
            if (e.a < 0.5) continue;
            ivec2 so = lowres_pixel(o, scale, size);
            vec3 xo = texelFetch(g_position, so, 0).xyz;
            vec3 no = texelFetch(g_normal, so, 0).xyz;
            float cn = max(dot(n, no), 0.0);
            cn *= cn;
            cn *= cn;
            cn *= cn;
            float dp = dot(n, xo - x) * inv_plane;
            float w = exp(-0.5 * (float(i * i + j * j) / (sigma * sigma) + dp * dp)) * cn;
            // spacing 0: only the centre (inv_plane = 0 would accept every neighbour).
            if (!(inv_plane > 0.0)) w = 0.0;
            sum += w * e.rgb;
            wsum += w;
        }
    }
    imageStore(out_e, q, vec4(sum / wsum, 1.0));
}
