//! Frustum culling of submeshes by their world-space bounds, per view (the camera, the
//! spot light, or each of a point light's six cube faces).
//!
//! The test is conservative: a box is culled only when all eight corners lie outside the
//! same clip plane (in homogeneous clip space, so corners behind the eye need no
//! division). A culled submesh cannot produce a fragment in that view, so the image is
//! bit-identical with and without culling (tests/suite/frame_plan.rs).

use crate::frame::gpu_scene::Draw;
use glam::{Mat4, Vec3, Vec4};

/// Whether the box [lo, hi] may intersect the frustum of `view_proj` (Vulkan clip space:
/// −w ≤ x, y ≤ w, 0 ≤ z ≤ w, which also holds for reversed Z). Boxes with non-finite
/// bounds are kept.
pub fn box_visible(view_proj: &Mat4, lo: Vec3, hi: Vec3) -> bool {
    if !(lo.is_finite() && hi.is_finite()) {
        return true;
    }
    let corners: [Vec4; 8] = std::array::from_fn(|i| {
        let p = Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        *view_proj * p.extend(1.0)
    });
    let outside = |f: &dyn Fn(&Vec4) -> bool| corners.iter().all(f);
    !(outside(&|c| c.x < -c.w)
        || outside(&|c| c.x > c.w)
        || outside(&|c| c.y < -c.w)
        || outside(&|c| c.y > c.w)
        || outside(&|c| c.z < 0.0)
        || outside(&|c| c.z > c.w))
}

/// Drawn and culled triangles of one view.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct ViewCull {
    pub view: String,
    pub drawn_triangles: u64,
    pub culled_triangles: u64,
}

/// Which draws the view sees (`enabled = false`: all of them), with the counts.
pub fn cull(draws: &[Draw], view_proj: &Mat4, enabled: bool, view: &str) -> (Vec<bool>, ViewCull) {
    let mut stats = ViewCull {
        view: view.to_string(),
        ..Default::default()
    };
    let visible: Vec<bool> = draws
        .iter()
        .map(|d| {
            let v = !enabled || box_visible(view_proj, d.bounds_min, d.bounds_max);
            let tris = d.index_count as u64 / 3;
            if v {
                stats.drawn_triangles += tris;
            } else {
                stats.culled_triangles += tris;
            }
            v
        })
        .collect();
    (visible, stats)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::camera::rh::proj::vulkan;
    use glam::camera::rh::view::look_at_mat4;

    fn camera() -> Mat4 {
        let proj = vulkan::perspective(60f32.to_radians(), 1.0, 100.0, 0.1);
        proj * look_at_mat4(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y)
    }

    #[test]
    fn boxes_in_front_are_kept_and_boxes_behind_or_aside_are_culled() {
        let vp = camera();
        assert!(box_visible(&vp, Vec3::splat(-0.5), Vec3::splat(0.5)));
        // Behind the eye.
        assert!(!box_visible(
            &vp,
            Vec3::new(-0.5, -0.5, 6.0),
            Vec3::new(0.5, 0.5, 7.0)
        ));
        // Far to the side.
        assert!(!box_visible(
            &vp,
            Vec3::new(50.0, -0.5, -1.0),
            Vec3::new(51.0, 0.5, 0.0)
        ));
        // Straddling the eye (some corners behind): kept.
        assert!(box_visible(
            &vp,
            Vec3::new(-1.0, -1.0, 4.0),
            Vec3::new(1.0, 1.0, 6.0)
        ));
        // Beyond the far plane.
        assert!(!box_visible(
            &vp,
            Vec3::new(-1.0, -1.0, -300.0),
            Vec3::new(1.0, 1.0, -200.0)
        ));
        // Non-finite bounds are never culled.
        assert!(box_visible(&vp, Vec3::splat(f32::NAN), Vec3::ONE));
    }
}
