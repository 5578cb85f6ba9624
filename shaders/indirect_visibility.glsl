// Pixel-light visibility (beyond the thesis), included by indirect_common.glsl where it
// is used: the RSM and the G-buffer it reads are declared there.
// Visibility of the pixel light at xp from the receiver x (beyond the thesis;
// `--visibility rsm|rsm-camera`). Eq. 1 has none, so light leaks through every object
// between them. The segment xp -> x is tested at frame.counts.w points y (t = (i +
// 1/2) / steps, endpoints excluded). A depth map stores only the first surface along each
// ray, so "behind a surface" is either inside an object or in the air that the object
// hides; the tests below tell them apart as well as one or two views can:
// - light (VISIBILITY_RSM): the light sees a surface s in front of y along its ray, and y
//   lies behind s by more than eps_l and less than the thickness frame.misc.y (an
//   assumed object depth: shadowed air further behind an occluder counts as air);
// - camera (VISIBILITY_RSM_CAMERA, in addition): the camera's G-buffer also has a surface
//   in front of y at y's pixel (by more than eps_c). Air behind an occluder as seen from
//   the light is mostly visible from the camera, so the point is hidden only where both
//   views agree that it is inside something.
// Guards: y outside a map (w <= 0, uv outside [0, 1)) or over an empty texel / background
// pixel tells nothing and counts as visible (a leak rather than a false shadow). eps_l =
// 2 RSM texel footprints at s's distance and eps_c = 2 pixel footprints at the camera
// surface's distance: each map is sampled at texel centres, so a sloped surface's depth
// varies by about a footprint within a texel, and receivers and pixel lights on one
// surface must stay visible.
// Light li's maps (the pixel light's own light: a surface another light sees tells
// nothing about this one's rays).
bool behind_light_surface(vec3 y, int li, float thickness) {
    vec3 l = frame.light_pos[li].xyz;
    int layer = light_first_layer(li) + (light_uses_cube(li) ? cube_face(y - l) : 0);
    vec4 h = frame.face_view_proj[layer] * vec4(y, 1.0);
    if (!(h.w > 0.0)) return false;
    vec2 uv = h.xy / h.w * 0.5 + 0.5;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, vec2(1.0)))) return false;
    vec4 s = texelFetch(rsm_position, ivec3(ivec2(uv * float(frame.counts.x)), layer), 0);
    if (!(s.w > 0.5)) return false;
    float ds = light_depth(li, s.xyz);
    float behind = light_depth(li, y) - ds;
    return behind > 2.0 * frame.spot_cos[li].w * light_scale(li, ds) && behind < thickness;
}

bool behind_camera_surface(vec3 y) {
    vec4 h = camera_view_proj() * vec4(y, 1.0);
    if (!(h.w > 0.0)) return false;
    vec2 uv = h.xy / h.w * 0.5 + 0.5;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, vec2(1.0)))) return false;
    vec4 g = texelFetch(g_position, ivec2(uv * frame.screen.xy), 0);
    if (!(g.w > 0.0)) return false; // background (cleared to 0)
    return length(y - frame.camera_pos.xyz) - g.w > 2.0 * frame.interp.z * g.w;
}

// li: the light whose RSM holds the pixel light at xp.
float vpl_visibility(vec3 x, vec3 xp, int li) {
    int steps = min(int(frame.counts.w), MAX_VISIBILITY_STEPS);
    float thickness = frame.misc.y;
    bool camera = frame.modes.w == VISIBILITY_RSM_CAMERA;
    for (int i = 0; i < steps; ++i) {
        vec3 y = mix(xp, x, (float(i) + 0.5) / float(steps));
        if (behind_light_surface(y, li, thickness) && (!camera || behind_camera_surface(y)))
            return 0.0;
    }
    return 1.0;
}
