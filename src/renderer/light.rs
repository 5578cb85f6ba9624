//! Camera and light geometry: view-projections, the light's frusta and cube faces.

use super::*;

/// Camera view-projection for Vulkan (y down in NDC so images are upright) with reversed
/// Z: depth 1 at the near plane, 0 at the far plane (the standard matrix with near and far
/// swapped). Depth-precision guard: with a float depth buffer this keeps near/far ratios of
/// 10⁶ free of z-fighting and of SSAO reconstruction banding.
pub fn camera_view_proj(scene: &Scene, width: u32, height: u32) -> Mat4 {
    let c = &scene.camera;
    let view = look_at_mat4(c.eye, c.target, c.up);
    let proj = vulkan::perspective(
        c.fov_y_deg.to_radians(),
        width as f32 / height as f32,
        c.far,
        c.near,
    );
    proj * view
}

/// Pixel coordinates (x right, y down, pixel centres at +0.5) of a world point, or None
/// when it is behind the camera.
pub fn project_to_pixel(scene: &Scene, width: u32, height: u32, p: Vec3) -> Option<(f32, f32)> {
    let clip = camera_view_proj(scene, width, height) * p.extend(1.0);
    if clip.w <= 0.0 {
        return None;
    }
    let ndc = clip.truncate() / clip.w;
    Some((
        (ndc.x * 0.5 + 0.5) * width as f32,
        (ndc.y * 0.5 + 0.5) * height as f32,
    ))
}

/// Half-angle (radians) of the spot light's shadow/RSM frustum: the outer cone plus a
/// margin so PCF taps at the cone's edge stay inside, at most 85°.
pub fn light_frustum_half_angle(outer_deg: f32) -> f32 {
    (outer_deg.to_radians() * 1.05 + 0.02).min(85f32.to_radians())
}

/// Near and far planes of the light's frusta: far just beyond the scene-bounds corner
/// farthest from the light at `position`.
fn light_depth_range(scene: &Scene, position: Vec3) -> (f32, f32) {
    let (lo, hi) = scene.bounds();
    let extent = if lo.is_finite() && hi.is_finite() {
        // Farthest bounds corner from the light.
        let mut far: f32 = 0.0;
        for i in 0..8 {
            let corner = Vec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            );
            far = far.max(corner.distance(position));
        }
        far
    } else {
        1.0
    };
    let far = (extent * 1.01).max(1e-6);
    // Depth precision guard: near is a fixed fraction of far (ratio 1e-3), so the float
    // depth buffer resolves the same relative depth at every scene scale.
    let near = far * 1e-3;
    (near, far)
}

/// Axes of a point light's cube faces, in layer order (+X −X +Y −Y +Z −Z; `cube_face`
/// and `cube_face_axis` in shaders/frame.glsl).
pub const CUBE_FACE_AXES: [Vec3; 6] = [
    Vec3::X,
    Vec3::NEG_X,
    Vec3::Y,
    Vec3::NEG_Y,
    Vec3::Z,
    Vec3::NEG_Z,
];

/// The cube face (index into `CUBE_FACE_AXES`) that sees direction `d` from a point
/// light: its major axis, ties to x then y (as `cube_face` in shaders/frame.glsl).
pub fn cube_face(d: Vec3) -> usize {
    let a = d.abs();
    if a.x >= a.y && a.x >= a.z {
        if d.x >= 0.0 {
            0
        } else {
            1
        }
    } else if a.y >= a.z {
        if d.y >= 0.0 {
            2
        } else {
            3
        }
    } else if d.z >= 0.0 {
        4
    } else {
        5
    }
}

/// View-projections of a point light's six cube faces: 90° square frusta along
/// `CUBE_FACE_AXES` from the light's position (up +y for the side faces, +z / −z looking
/// up / down), with the spot light's near/far rule.
pub fn cube_face_view_projs(scene: &Scene, position: Vec3) -> [Mat4; 6] {
    let (near, far) = light_depth_range(scene, position);
    let mut proj = vulkan::perspective(std::f32::consts::FRAC_PI_2, 1.0, near, far);
    // Exactly 90°: 1 / tan(π/4) is 1.0000001 in f32, which would leave the faces' frusta
    // a hair narrower than their cube faces.
    proj.x_axis.x = 1.0;
    proj.y_axis.y = proj.y_axis.y.signum();
    std::array::from_fn(|k| {
        let up = match k {
            2 => Vec3::Z,
            3 => Vec3::NEG_Z,
            _ => Vec3::Y,
        };
        proj * look_to_mat4(position, CUBE_FACE_AXES[k], up)
    })
}

/// The light's view-projection and the world size of one shadow-map texel at distance 1
/// from the light. Spot light: the square frustum enclosing the outer cone; point light:
/// cube face 0 (`cube_face_view_projs` has all six) and 2 / N; directional light: the
/// orthographic box of `directional_view_proj` for a camera image of `aspect` (width /
/// height), and its texel's world size.
/// (The scene's first light; `light_view_proj_of` takes any.)
pub fn light_view_proj(scene: &Scene, aspect: f32, shadow_size: u32) -> (Mat4, f32) {
    match scene.lights.first() {
        Some(light) => light_view_proj_of(scene, light, aspect, shadow_size),
        None => (Mat4::IDENTITY, 0.0),
    }
}

/// `light_view_proj` of one of the scene's lights.
pub fn light_view_proj_of(
    scene: &Scene,
    light: &Light,
    aspect: f32,
    shadow_size: u32,
) -> (Mat4, f32) {
    let (direction, outer_deg) = match &light.kind {
        LightKind::Spot {
            direction,
            outer_deg,
            ..
        } => (direction, outer_deg),
        LightKind::Point => {
            let faces = cube_face_view_projs(scene, light.position);
            return (faces[0], 2.0 / shadow_size as f32);
        }
        LightKind::Directional { direction } => {
            return directional_view_proj(scene, *direction, aspect, shadow_size);
        }
    };
    let dir = direction.normalize_or(Vec3::NEG_Y);
    // Any up vector not parallel to the axis.
    let up = if dir.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
    // look_to, not look_at(position + dir): far from the origin, position + dir rounds
    // back to position in f32 and the view matrix would be NaN.
    let view = look_to_mat4(light.position, dir, up);
    let half = light_frustum_half_angle(*outer_deg);
    let (near, far) = light_depth_range(scene, light.position);
    let proj = vulkan::perspective(2.0 * half, 1.0, near, far);
    let texel_world = 2.0 * half.tan() / shadow_size as f32;
    (proj * view, texel_world)
}

/// The steps of a directional light's window: its side is the scene's extent across the
/// light divided by √2 up to this many times.
pub const DIRECTIONAL_WINDOW_STEPS: i32 = 16;

/// How far (a fraction of the scene's extent across the light) the directional light's
/// window reaches beyond what the camera sees: the RSM's pixel lights there still light
/// the visible surfaces, and the casters just outside still shadow them.
pub const DIRECTIONAL_MARGIN: f32 = 0.15;

/// A directional light's orthographic view-projection and the world size of its texel.
///
/// - **Axes:** the light space is the world rotated to look along `direction` (origin
///   kept), so a window edge at a whole number of texels is a fixed grid in the world.
/// - **Depth:** the whole scene's extent along the light (plus 1 %), so every caster is
///   in the map, whatever the camera sees.
/// - **Window:** what the camera sees of the scene's box (where the frustum's corner rays,
///   cut at the box corner farthest from the eye, run inside it, and the box corners
///   inside the frustum) across the light, widened by `DIRECTIONAL_MARGIN` of the scene's
///   extent, clipped to that extent;
///   the square's side is the scene's extent / √2^k, the smallest step that covers it.
///   The texel size therefore changes only when the view crosses a step.
/// - **Texel snapping:** the window's centre lies on the texel grid, so as the camera moves
///   the texels move by whole texels and each one keeps seeing the same part of the
///   world: shadows and RSM samples do not swim.
///
/// An empty scene or a camera that sees none of it gets the scene's whole extent.
pub fn directional_view_proj(
    scene: &Scene,
    direction: Vec3,
    aspect: f32,
    shadow_size: u32,
) -> (Mat4, f32) {
    let dir = direction.normalize_or(Vec3::NEG_Y);
    let up = if dir.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
    let rot = look_to_mat4(Vec3::ZERO, dir, up);
    let (mut lo, mut hi) = scene.bounds();
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (Vec3::splat(-1.0), Vec3::splat(1.0));
    }
    let box_corner = |i: usize| {
        Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    };
    let rect = |points: &mut dyn Iterator<Item = Vec3>| {
        points.fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(a, b), p| {
                let q = rot.transform_point3(p);
                (a.min(q), b.max(q))
            },
        )
    };
    let (s_lo, s_hi) = rect(&mut (0..8).map(box_corner));
    // Guard: a scene that is a point across the light (one point, or a line along it)
    // still gets a window and a depth range that f32 can tell apart at its coordinates:
    // at least 1e-5 of their magnitude (and 1e-12 at the origin), here and in `pad` below
    // (directional_light::degenerate_scenes_get_a_finite_window).
    let magnitude = s_lo.abs().max(s_hi.abs());
    let full = ((s_hi - s_lo).truncate().max_element() * 1.02)
        .max(1e-5 * magnitude.truncate().max_element())
        .max(1e-12);
    let scene_mid = (s_lo + s_hi).truncate() * 0.5;
    // What the camera sees of the scene: where its four corner rays (up to the farthest
    // scene corner) run inside the scene's box, and the box corners inside its frustum.
    let c = &scene.camera;
    let farthest = (0..8)
        .map(|i| box_corner(i).distance(c.eye))
        .fold(0.0f32, f32::max);
    let cut = c.far.min(farthest.max(c.near * 2.0));
    let fwd = (c.target - c.eye).normalize_or(Vec3::NEG_Z);
    let right = fwd.cross(c.up).normalize_or(Vec3::X);
    let cam_up = right.cross(fwd);
    let ty = (c.fov_y_deg.to_radians() * 0.5).tan();
    let tx = ty * aspect;
    let mut seen = Vec::with_capacity(16);
    for i in 0..4 {
        let sx = if i & 1 == 0 { -tx } else { tx };
        let sy = if i & 2 == 0 { -ty } else { ty };
        // Points eye + ray t, t the distance along the view axis.
        let ray = fwd + right * sx + cam_up * sy;
        // Slab test. A ray parallel to a slab divides by zero: ±inf keeps it when the eye
        // is between the slab's planes and excludes it otherwise, as it should.
        let (mut t0, mut t1) = (c.near, cut);
        for k in 0..3 {
            let (o, d) = (c.eye[k], ray[k]);
            let (a, b) = ((lo[k] - o) / d, (hi[k] - o) / d);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        if t0 <= t1 {
            seen.push(c.eye + ray * t0);
            seen.push(c.eye + ray * t1);
        }
    }
    let view = look_to_mat4(c.eye, fwd, cam_up);
    let proj = vulkan::perspective(c.fov_y_deg.to_radians(), aspect, c.near, cut);
    for i in 0..8 {
        let h = proj * view * box_corner(i).extend(1.0);
        if h.w > 0.0 && h.x.abs() <= h.w && h.y.abs() <= h.w && (0.0..=h.w).contains(&h.z) {
            seen.push(box_corner(i));
        }
    }
    let (v_lo, v_hi) = rect(&mut seen.into_iter());
    let margin = DIRECTIONAL_MARGIN * full;
    let r_lo = (v_lo.truncate() - margin).max(s_lo.truncate());
    let r_hi = (v_hi.truncate() + margin).min(s_hi.truncate());
    let (centre, need) = if r_lo.cmplt(r_hi).all() && r_lo.is_finite() && r_hi.is_finite() {
        ((r_lo + r_hi) * 0.5, (r_hi - r_lo).max_element())
    } else {
        (scene_mid, full)
    };
    let k = ((full / need).log2() * 2.0)
        .floor()
        .clamp(0.0, DIRECTIONAL_WINDOW_STEPS as f32);
    let side = full * 0.5f32.powf(k * 0.5);
    let texel = side / shadow_size as f32;
    let centre = (centre / texel).round() * texel;
    // View space looks down -z: the distance along the light is -z.
    let (d_near, d_far) = (-s_hi.z, -s_lo.z);
    let pad = 0.01 * (d_far - d_near) + 1e-5 * magnitude.z + 1e-12;
    let proj = vulkan::orthographic(
        centre.x - 0.5 * side,
        centre.x + 0.5 * side,
        centre.y - 0.5 * side,
        centre.y + 0.5 * side,
        d_near - pad,
        d_far + pad,
    );
    (proj * rot, texel)
}

/// Whether the scene's light renders its shadow map / RSM as `shared::CUBE_FACES` cube
/// faces: a point light, or (with `WideSpot::Cube`) a spot whose outer half-angle is above
/// `shared::WIDE_SPOT_DEG`.
/// (The scene's first light; `light_uses_cube_of` takes any.)
pub fn light_uses_cube(scene: &Scene, s: &Settings) -> bool {
    scene
        .lights
        .first()
        .is_some_and(|l| light_uses_cube_of(l, s))
}

/// `light_uses_cube` of one light.
pub fn light_uses_cube_of(light: &Light, s: &Settings) -> bool {
    match &light.kind {
        LightKind::Point => true,
        LightKind::Spot { outer_deg, .. } => {
            s.wide_spot == WideSpot::Cube && *outer_deg > shared::WIDE_SPOT_DEG as f32
        }
        LightKind::Directional { .. } => false,
    }
}

/// Shadow map / RSM layers of one light: 1 (a spot or directional light) or
/// `shared::CUBE_FACES` (point light, wide spot: `light_uses_cube_of`).
pub fn light_layers_of(light: &Light, s: &Settings) -> u32 {
    if light_uses_cube_of(light, s) {
        shared::CUBE_FACES
    } else {
        1
    }
}

/// Shadow map / RSM layers of all the scene's lights (each light's consecutive, in the
/// scene's order; 1 for a scene without light, whose map stays empty).
pub fn light_layers(scene: &Scene, s: &Settings) -> u32 {
    let n: u32 = scene.lights.iter().map(|l| light_layers_of(l, s)).sum();
    n.max(1)
}

/// Each light's layers (`light_layers_of`): the shape of the shadow map / RSM array, which
/// a renderer keeps (`Renderer::update_uniforms` refuses a scene of another shape).
pub fn light_layer_shape(scene: &Scene, s: &Settings) -> Vec<u32> {
    scene.lights.iter().map(|l| light_layers_of(l, s)).collect()
}

/// Angle (radians) between the unit vector `u` and the nearest direction of cube face
/// `face`'s frustum (0 when `u` lies in it): the nearest point of the face's four edges'
/// great-circle arcs, in f64.
pub fn cube_face_angle(u: Vec3, face: usize) -> f64 {
    let u = u.as_dvec3().normalize_or(glam::DVec3::NEG_Y);
    let axis = CUBE_FACE_AXES[face].as_dvec3();
    let (e1, e2) = axis.any_orthonormal_pair();
    // Inside the face's frustum: the axis component is the largest (|u.e| ≤ u.axis).
    let along = u.dot(axis);
    if along > 0.0 && u.dot(e1).abs() <= along && u.dot(e2).abs() <= along {
        return 0.0;
    }
    let corners = [
        axis - e1 - e2,
        axis + e1 - e2,
        axis + e1 + e2,
        axis - e1 + e2,
    ]
    .map(|c| c.normalize());
    let angle = |a: glam::DVec3| u.dot(a).clamp(-1.0, 1.0).acos();
    (0..4)
        .map(|i| {
            let (a, b) = (corners[i], corners[(i + 1) % 4]);
            let n = a.cross(b).normalize();
            let p = u - u.dot(n) * n;
            // The arc's nearest point is the projection of u onto its plane when that lies
            // between a and b (and u is not the plane's normal itself).
            if p.length() > 1e-12 && a.cross(p).dot(n) >= 0.0 && p.cross(b).dot(n) >= 0.0 {
                u.dot(n).abs().atan2(p.length())
            } else {
                angle(a).min(angle(b))
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// Bit k set: cube face k is rendered (all six for a point light). A wide spot's face is
/// skipped when every direction of its frustum is farther from the spot axis than the
/// outer cone plus a margin: the largest normal offset (2 K t, `direct_light.frag`, as an
/// angle) and 0.5°, so no receiver inside the cone looks its shadow up in a skipped face.
/// Skipped faces are not rendered and hold no flux and no occluder (`Rsm::record`).
/// (The scene's first light; `cube_faces_rendered_of` takes any.)
pub fn cube_faces_rendered(scene: &Scene, s: &Settings) -> u32 {
    scene
        .lights
        .first()
        .map_or((1u32 << shared::CUBE_FACES) - 1, |l| {
            cube_faces_rendered_of(l, s)
        })
}

/// `cube_faces_rendered` of one light (1 for a light of one layer).
pub fn cube_faces_rendered_of(light: &Light, s: &Settings) -> u32 {
    let all = (1u32 << light_layers_of(light, s)) - 1;
    match &light.kind {
        LightKind::Spot {
            direction,
            outer_deg,
            ..
        } if light_uses_cube_of(light, s) => {
            let dir = direction.normalize_or(Vec3::NEG_Y);
            let texel = 2.0 / s.shadow_map_size as f64;
            let margin = 2.0 * s.shadow_normal_offset.max(0.0) as f64 * texel + 0.5f64.to_radians();
            let limit = (*outer_deg as f64).to_radians() + margin;
            (0..shared::CUBE_FACES as usize)
                .filter(|&k| cube_face_angle(dir, k) <= limit)
                .fold(0, |m, k| m | (1 << k))
        }
        _ => all,
    }
}
