// The SSAO estimator of ssao.comp (thesis 3.1), also used by ssao_upsample.comp to
// estimate half-resolution AO again at full resolution where the blocks lie on other
// surfaces. Include after ssao_common.glsl and after declaring
//   sampler2D depth_tex   (the G-buffer depth) and
//   vec4 kernel[MAX_SSAO_SAMPLES]   (xyz tangent space, z along the normal, |xyz| <= 1).
//
// Takes `count` kernel samples s_i = x + R * (t k.x + b k.y + n k.z) in the hemisphere
// around the normal n at x, in the tangent frame (t, b) rotated by rot = (cos, sin). A
// sample is occluded when the visible surface at its screen position is in front of it.
// The kernel directions are cosine-distributed and the lengths |k_i| uniform in (0, 1],
// so the expected fraction of occluded samples is E_w[1 - t(w)/R] over cosine-weighted
// directions: the same linear falloff the ray-traced reference (`bounce reference ao`)
// integrates. Two non-boolean weights: the range term fades occluders farther than R from
// x to zero at 2R (a foreground object far in front is not an occluder), and the normal
// term removes occluders that lie in x's tangent plane (self-occlusion on flat and gently
// curved surfaces). Returns the summed occlusion (divide by count for 1 - AO).
float ssao_occlusion(vec3 x, vec3 n, vec2 rot, float R, float bias, float normal_sin,
                     uint count) {
    ivec2 size = ivec2(frame.screen.xy);
    vec3 eye = frame.camera_pos.xyz;
    vec3 a = abs(n.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
    vec3 t0 = normalize(cross(a, n));
    vec3 b0 = cross(n, t0);
    vec3 t = t0 * rot.x + b0 * rot.y;
    vec3 b = cross(n, t);
    float occlusion = 0.0;
    // The transforms are linear, so they are taken apart once per pixel (the same
    // estimator, a third of the arithmetic per sample): a sample's clip position is
    // c0 + k.x ct + k.y cb + k.z cn, and an occluder's homogeneous world position
    // w0 + q.x wx + q.y wy + dq wz (reconstruct() written out).
    vec4 c0 = frame.view_proj * vec4(x, 1.0);
    vec4 ct = frame.view_proj * vec4(t * R, 0.0);
    vec4 cb = frame.view_proj * vec4(b * R, 0.0);
    vec4 cn = frame.view_proj * vec4(n * R, 0.0);
    for (uint i = 0u; i < count; ++i) {
        vec3 k = kernel[i].xyz;
        vec4 c = c0 + ct * k.x + cb * k.y + cn * k.z;
        if (c.w <= 0.0) continue;
        vec2 uv = (c.xy / c.w) * 0.5 + 0.5;
        // Off-screen samples count as unoccluded (the screen-space method cannot see there).
        if (any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, vec2(1.0)))) continue;
        ivec2 q = clamp(ivec2(uv * frame.screen.xy), ivec2(0), size - 1);
        float dq = texelFetch(depth_tex, q, 0).r;
        if (dq <= 0.0) continue;
        vec3 occ = reconstruct(q, dq);
        vec3 s = x + (t * k.x + b * k.y + n * k.z) * R;
        // Bias relative to R so the result does not change with the scene's scale.
        if (distance(occ, eye) >= distance(s, eye) - bias * R) continue;
        vec3 v = occ - x;
        float dist = length(v);
        // Guard: an occluder at x itself has no direction.
        if (dist <= 1e-6 * R) continue;
        float range = clamp(2.0 - dist / R, 0.0, 1.0);
        float normal_term = clamp(dot(n, v / dist) / normal_sin, 0.0, 1.0);
        occlusion += range * normal_term;
    }
    return occlusion;
}
