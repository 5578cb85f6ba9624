// SSAO (thesis 3.1): what ssao.comp, the blurs and the half-resolution upsample share.
// Include after frame.glsl.
#ifndef BOUNCE_SSAO_COMMON_GLSL
#define BOUNCE_SSAO_COMMON_GLSL

// reconstruct(p, depth): the world position of G-buffer pixel p at `depth`, the inverse
// view-projection taken apart once per invocation into a linear map of (p.x, p.y, depth)
// (ssao_setup_reconstruct() fills it).
vec4 ssao_w0, ssao_wx, ssao_wy, ssao_wz;
void ssao_setup_reconstruct() {
    vec2 ndc_scale = 2.0 * frame.screen.zw;
    ssao_wx = frame.inv_view_proj[0] * ndc_scale.x;
    ssao_wy = frame.inv_view_proj[1] * ndc_scale.y;
    ssao_wz = frame.inv_view_proj[2];
    ssao_w0 = frame.inv_view_proj * vec4(frame.screen.zw - 1.0, 0.0, 1.0);
}
vec3 reconstruct(ivec2 p, float depth) {
    vec4 w = ssao_w0 + ssao_wx * float(p.x) + ssao_wy * float(p.y) + ssao_wz * depth;
    return w.xyz / w.w;
}

// The bilateral blur's and the upsample's surface weight of a tap at position xq with
// normal nq for the centre (xc, nc): max(nc . nq, 0)^SSAO_BLUR_NORMAL_POWER (= 8, by
// squaring) times exp(-(distance to the centre's tangent plane * inv_tol)^2), inv_tol =
// 1 / (plane tolerance * radius).
float ssao_surface_weight(vec3 nc, vec3 xc, vec3 nq, vec3 xq, float inv_tol) {
    float plane = abs(dot(nc, xq - xc)) * inv_tol;
    float c = max(dot(nc, nq), 0.0);
    c *= c;
    c *= c;
    c *= c;
    return c * exp(-plane * plane);
}

// The blur's footprint along one axis, on the grid SSAO was estimated on.
// Full resolution (scale 1): offsets -2..1, weights 1: exactly one period of the 4x4
// rotation noise, so the noise pattern averages out (the thesis' 4x4 blur).
// Half resolution (scale 2): the estimate uses the 2x2 top-left corner of the noise tile
// (four rotations a quarter turn apart), and the footprint is offsets -1..1 with the tent
// weights 1, 2, 1: each of the two noise phases gets weight 2, so the pattern averages
// out too, over 3 blocks = 6 pixels (a 4x4 box over blocks would span 8).
int ssao_blur_taps(int scale) {
    return scale == 1 ? SSAO_NOISE_SIZE : 3;
}
int ssao_blur_offset(int scale, int i) {
    return scale == 1 ? i - SSAO_NOISE_SIZE / 2 : i - 1;
}
float ssao_blur_weight(int scale, int i) {
    return scale == 1 ? 1.0 : (i == 1 ? 2.0 : 1.0);
}

// The period of the rotation noise on SSAO's grid: the 4x4 tile at full resolution, its
// top-left 2x2 (rotations (k + 1/2)/16 turns for k = 0, 8, 12, 4: a quarter turn apart) at
// half resolution, so that the tent blur above cancels it.
int ssao_noise_period(int scale) {
    return SSAO_NOISE_SIZE / scale;
}

#endif
