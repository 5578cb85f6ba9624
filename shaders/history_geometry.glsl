// The temporal history's geometry: what the previous frame's pixel saw, one RGBA16UI texel
// per pixel (8 bytes instead of a copy of the G-buffer's position and normal, 24). Written
// after the accumulation from this frame's G-buffer (temporal_geometry.comp), read the next
// frame by the accumulation, the history fill and the temporal gradient; the includer
// declares `hgeom` (rgba16ui).
//
// - xy: the fp32 bits of the distance from the camera to the point (G-buffer position.w),
//   high half in x. The point is that distance along the ray through the pixel's centre,
//   which the previous frame's inverse view-projection and camera position give back
//   (the rasterizer's point at a pixel lies on that ray), to fp32 precision.
// - zw: the normal, octahedral, 16 bits per component (about 0.003 degrees).
// - 0 everywhere: no history (the background, or no frame yet).
#ifndef BOUNCE_HISTORY_GEOMETRY_GLSL
#define BOUNCE_HISTORY_GEOMETRY_GLSL

vec2 sign_not_zero(vec2 v) {
    return vec2(v.x >= 0.0 ? 1.0 : -1.0, v.y >= 0.0 ? 1.0 : -1.0);
}

// n (unit length) on the octahedron unfolded onto [-1, 1]^2.
vec2 oct_encode(vec3 n) {
    // Guard: a zero normal (never written by the G-buffer on geometry) gives 0/0, NaN,
    // whose conversion to uint is undefined; the floor keeps the quotient finite.
    vec3 a = n / max(abs(n.x) + abs(n.y) + abs(n.z), 1e-30);
    return a.z >= 0.0 ? a.xy : (1.0 - abs(a.yx)) * sign_not_zero(a.xy);
}

vec3 oct_decode(vec2 e) {
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    if (n.z < 0.0) n.xy = (1.0 - abs(n.yx)) * sign_not_zero(n.xy);
    return normalize(n);
}

// The texel for a point at distance `dist` (> 0) from the camera with normal n.
uvec4 encode_history_geometry(float dist, vec3 n) {
    uint d = floatBitsToUint(dist);
    uvec2 o = uvec2(round(clamp(oct_encode(n) * 0.5 + 0.5, 0.0, 1.0) * 65535.0));
    return uvec4(d >> 16u, d & 0xffffu, o);
}

mat4 prev_inv_view_proj() {
    int k = frame_zero();
    return mat4(frame.prev_inv_view_proj[k], frame.prev_inv_view_proj[k + 1],
                frame.prev_inv_view_proj[k + 2], frame.prev_inv_view_proj[k + 3]);
}

// What the previous frame's pixel q (of a size-pixel screen) saw: false where it saw
// nothing; else its world position and normal.
bool history_geometry(ivec2 q, ivec2 size, out vec3 position, out vec3 normal) {
    uvec4 g = imageLoad(hgeom, q);
    float dist = uintBitsToFloat((g.x << 16u) | g.y);
    normal = oct_decode(vec2(g.zw) / 65535.0 * 2.0 - 1.0);
    // The ray through q's centre: its point at NDC depth 1/2 (in front of the camera for
    // any perspective projection) seen from the previous camera.
    vec2 ndc = (vec2(q) + 0.5) / vec2(size) * 2.0 - 1.0;
    vec4 w = prev_inv_view_proj() * vec4(ndc, 0.5, 1.0);
    vec3 eye = frame.prev_camera_pos.xyz;
    position = eye + dist * normalize(w.xyz / w.w - eye);
    return dist > 0.0;
}

#endif
