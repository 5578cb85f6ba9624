//! The built-in scene: a Cornell-style room (red left wall, green right wall, white floor,
//! ceiling and back wall, open towards +z) with a short and a tall white box and one spot
//! light. Units are metres, y is up and the camera looks down -z.
//!
//! All numbers are public constants so tests (and documentation) can refer to them.

use super::{Camera, Light, LightKind, Material, Scene, Submesh, Vertex};
use glam::{Mat3, Vec3};

/// Lower corner of the room (floor at y = 0, left wall at x = -1, back wall at z = -1).
pub const ROOM_MIN: Vec3 = Vec3::new(-1.0, 0.0, -1.0);
/// Upper corner of the room (ceiling at y = 2, right wall at x = +1, open side at z = +1).
pub const ROOM_MAX: Vec3 = Vec3::new(1.0, 2.0, 1.0);
/// Every room surface is an `ROOM_GRID` × `ROOM_GRID` grid of quads.
pub const ROOM_GRID: u32 = 8;
/// Number of room surfaces (floor, ceiling, back, left, right).
pub const ROOM_SURFACES: usize = 5;
/// Triangles of the room alone (what `include_default_room` adds to a scene file).
pub const ROOM_TRIANGLES: usize = ROOM_SURFACES * (ROOM_GRID * ROOM_GRID * 2) as usize;
/// Triangles of one box (6 faces × 2).
pub const BOX_TRIANGLES: usize = 12;
/// Triangles of the whole built-in scene (room + two boxes) = 664.
pub const DEFAULT_SCENE_TRIANGLES: usize = ROOM_TRIANGLES + 2 * BOX_TRIANGLES;

/// Albedo of the left wall (x = -1).
pub const RED: Vec3 = Vec3::new(0.63, 0.065, 0.05);
/// Albedo of the right wall (x = +1).
pub const GREEN: Vec3 = Vec3::new(0.14, 0.45, 0.091);
/// Albedo of floor, ceiling, back wall and both boxes.
pub const WHITE: Vec3 = Vec3::new(0.725, 0.71, 0.68);

/// Centre of the short box.
pub const SHORT_BOX_CENTER: Vec3 = Vec3::new(0.35, 0.3, 0.25);
/// Full size (x, y, z) of the short box before rotation.
pub const SHORT_BOX_SIZE: Vec3 = Vec3::new(0.6, 0.6, 0.6);
/// Rotation of the short box about +y, degrees.
pub const SHORT_BOX_YAW_DEG: f32 = -17.0;
/// Centre of the tall box.
pub const TALL_BOX_CENTER: Vec3 = Vec3::new(-0.35, 0.6, -0.35);
/// Full size (x, y, z) of the tall box before rotation.
pub const TALL_BOX_SIZE: Vec3 = Vec3::new(0.6, 1.2, 0.6);
/// Rotation of the tall box about +y, degrees.
pub const TALL_BOX_YAW_DEG: f32 = 17.0;

/// Camera position.
pub const CAMERA_EYE: Vec3 = Vec3::new(0.0, 1.0, 4.0);
/// Point the camera looks at.
pub const CAMERA_TARGET: Vec3 = Vec3::new(0.0, 1.0, 0.0);
/// Camera up vector.
pub const CAMERA_UP: Vec3 = Vec3::Y;
/// Vertical field of view, degrees.
pub const CAMERA_FOV_Y_DEG: f32 = 40.0;
/// Near plane distance.
pub const CAMERA_NEAR: f32 = 0.05;
/// Far plane distance.
pub const CAMERA_FAR: f32 = 20.0;

/// Spot light position (just under the ceiling).
pub const LIGHT_POSITION: Vec3 = Vec3::new(0.0, 1.9, 0.3);
/// The point the spot light is aimed at; its direction is
/// `(LIGHT_TARGET - LIGHT_POSITION).normalize()`.
pub const LIGHT_TARGET: Vec3 = Vec3::new(0.1, 0.0, -0.1);
/// Spot light inner half-angle (full intensity), degrees.
pub const LIGHT_INNER_DEG: f32 = 40.0;
/// Spot light outer half-angle (zero intensity), degrees.
pub const LIGHT_OUTER_DEG: f32 = 55.0;
/// Spot light intensity along its axis, W/sr.
pub const LIGHT_INTENSITY: f32 = 6.0;
/// Spot light colour.
pub const LIGHT_COLOR: Vec3 = Vec3::ONE;

/// Geometry of the room alone: vertices, indices, submeshes and materials in `Scene`'s
/// layout (submesh `i` uses material `i`; names "floor", "ceiling", "back", "left", "right").
pub(crate) type RoomGeometry = (Vec<Vertex>, Vec<u32>, Vec<Submesh>, Vec<Material>);

/// Geometry under construction, in `Scene`'s layout.
#[derive(Default)]
struct Builder {
    vertices: Vec<Vertex>,
    indices: Vec<u32>,
    submeshes: Vec<Submesh>,
    materials: Vec<Material>,
}

/// The six faces of a box as (outward normal, u, v) with u × v = normal; u, v span the
/// face (CCW from outside).
pub const BOX_FACES: [(Vec3, Vec3, Vec3); 6] = [
    (Vec3::X, Vec3::NEG_Z, Vec3::Y),
    (Vec3::NEG_X, Vec3::Z, Vec3::Y),
    (Vec3::Y, Vec3::X, Vec3::NEG_Z),
    (Vec3::NEG_Y, Vec3::X, Vec3::Z),
    (Vec3::Z, Vec3::X, Vec3::Y),
    (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
];

impl Builder {
    /// Adds a parallelogram `origin + s*u + t*v` (s, t in [0, 1]) split into `n`×`n` quads
    /// to the submesh being built. `u × v` must point along `normal`, which makes the
    /// triangles counter-clockwise seen from the side the normal points to.
    fn grid(&mut self, origin: Vec3, u: Vec3, v: Vec3, normal: Vec3, n: u32) {
        let base = self.vertices.len() as u32;
        let inv = 1.0 / n as f32;
        for j in 0..=n {
            for i in 0..=n {
                let (s, t) = (i as f32 * inv, j as f32 * inv);
                self.vertices.push(Vertex {
                    pos: (origin + u * s + v * t).into(),
                    normal: normal.into(),
                    uv: [s, 1.0 - t],
                });
            }
        }
        let row = n + 1;
        for j in 0..n {
            for i in 0..n {
                let a = base + j * row + i;
                let (b, c, d) = (a + 1, a + row + 1, a + row);
                self.indices.extend_from_slice(&[a, b, c, a, c, d]);
            }
        }
    }

    /// Closes the submesh that started at index `first_index` and gives it a new material.
    fn finish(&mut self, name: &str, albedo: Vec3, first_index: usize, first_vertex: usize) {
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for v in &self.vertices[first_vertex..] {
            lo = lo.min(Vec3::from(v.pos));
            hi = hi.max(Vec3::from(v.pos));
        }
        self.submeshes.push(Submesh {
            name: name.to_owned(),
            first_index: first_index as u32,
            index_count: (self.indices.len() - first_index) as u32,
            material: self.materials.len(),
            bounds_min: lo,
            bounds_max: hi,
        });
        self.materials.push(Material {
            name: name.to_owned(),
            albedo,
            texture: None,
        });
    }

    /// One room surface as its own submesh + material.
    fn surface(&mut self, name: &str, albedo: Vec3, origin: Vec3, u: Vec3, v: Vec3) {
        let (fi, fv) = (self.indices.len(), self.vertices.len());
        let normal = u.cross(v).normalize();
        self.grid(origin, u, v, normal, ROOM_GRID);
        self.finish(name, albedo, fi, fv);
    }

    /// A box of full size `size` centred at `center`, rotated `yaw_deg` about +y: six
    /// flat-shaded faces (own vertices each) with outward normals, CCW from outside.
    fn cuboid(&mut self, name: &str, albedo: Vec3, center: Vec3, size: Vec3, yaw_deg: f32) {
        let (fi, fv) = (self.indices.len(), self.vertices.len());
        let rot = Mat3::from_rotation_y(yaw_deg.to_radians());
        let h = size * 0.5;
        for (n, u, v) in BOX_FACES {
            let (n_l, u_l, v_l) = (n * h, u * h, v * h);
            let origin = center + rot * (n_l - u_l - v_l);
            self.grid(origin, rot * (2.0 * u_l), rot * (2.0 * v_l), rot * n, 1);
        }
        self.finish(name, albedo, fi, fv);
    }

    fn room(&mut self) {
        let (lo, hi) = (ROOM_MIN, ROOM_MAX);
        let d = hi - lo;
        let (dx, dy, dz) = (Vec3::X * d.x, Vec3::Y * d.y, Vec3::Z * d.z);
        self.surface("floor", WHITE, Vec3::new(lo.x, lo.y, hi.z), dx, -dz);
        self.surface("ceiling", WHITE, Vec3::new(lo.x, hi.y, lo.z), dx, dz);
        self.surface("back", WHITE, Vec3::new(lo.x, lo.y, lo.z), dx, dy);
        self.surface("left", RED, Vec3::new(lo.x, lo.y, hi.z), -dz, dy);
        self.surface("right", GREEN, Vec3::new(hi.x, lo.y, lo.z), dz, dy);
    }
}

/// The room's walls, floor and ceiling without the boxes (used by `include_default_room`).
pub(crate) fn room() -> RoomGeometry {
    let mut b = Builder::default();
    b.room();
    (b.vertices, b.indices, b.submeshes, b.materials)
}

/// The default camera.
pub fn camera() -> Camera {
    Camera {
        eye: CAMERA_EYE,
        target: CAMERA_TARGET,
        up: CAMERA_UP,
        fov_y_deg: CAMERA_FOV_Y_DEG,
        near: CAMERA_NEAR,
        far: CAMERA_FAR,
    }
}

/// The default spot light.
pub fn light() -> Light {
    Light {
        position: LIGHT_POSITION,
        kind: LightKind::Spot {
            direction: (LIGHT_TARGET - LIGHT_POSITION).normalize(),
            inner_deg: LIGHT_INNER_DEG,
            outer_deg: LIGHT_OUTER_DEG,
        },
        intensity: LIGHT_INTENSITY,
        color: LIGHT_COLOR,
    }
}

/// A white point light of `intensity` W/sr at `position` (the built-in scene has a spot
/// light; tests swap this in).
pub fn point_light(position: Vec3, intensity: f32) -> Light {
    Light {
        position,
        kind: LightKind::Point,
        intensity,
        color: LIGHT_COLOR,
    }
}

/// The whole built-in scene (room, two boxes, camera, one spot light).
pub(crate) fn build() -> Scene {
    let mut b = Builder::default();
    b.room();
    b.cuboid(
        "short_box",
        WHITE,
        SHORT_BOX_CENTER,
        SHORT_BOX_SIZE,
        SHORT_BOX_YAW_DEG,
    );
    b.cuboid(
        "tall_box",
        WHITE,
        TALL_BOX_CENTER,
        TALL_BOX_SIZE,
        TALL_BOX_YAW_DEG,
    );
    Scene {
        name: "default".to_owned(),
        vertices: b.vertices,
        indices: b.indices,
        submeshes: b.submeshes,
        materials: b.materials,
        textures: Vec::new(),
        camera: camera(),
        lights: vec![light()],
        keyframes: Default::default(),
    }
}

/// Triangles of one panel of `with_offscreen_panels`.
pub const OFFSCREEN_PANEL_TRIANGLES: usize = 2 * 64 * 64;

/// The built-in scene plus `n` finely tessellated panels (64×64 quads each, one submesh
/// each) behind the camera and outside the spot light's frustum: geometry that culling
/// removes from every view without changing the image (for `bounce bench --plan`).
pub fn with_offscreen_panels(n: usize) -> Scene {
    let mut scene = build();
    let mut b = Builder {
        vertices: std::mem::take(&mut scene.vertices),
        indices: std::mem::take(&mut scene.indices),
        submeshes: std::mem::take(&mut scene.submeshes),
        materials: std::mem::take(&mut scene.materials),
    };
    for k in 0..n {
        let (fi, fv) = (b.indices.len(), b.vertices.len());
        let origin = Vec3::new(
            -2.0 + (k % 5) as f32,
            (k / 5 % 4) as f32,
            CAMERA_EYE.z + 1.0 + (k / 20) as f32,
        );
        b.grid(origin, Vec3::X * 0.8, Vec3::Y * 0.8, Vec3::Z, 64);
        b.finish(&format!("offscreen_panel_{k}"), WHITE, fi, fv);
    }
    scene.vertices = b.vertices;
    scene.indices = b.indices;
    scene.submeshes = b.submeshes;
    scene.materials = b.materials;
    scene.name = format!("default + {n} panels behind the camera");
    scene
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pos(s: &Scene, i: u32) -> Vec3 {
        Vec3::from(s.vertices[i as usize].pos)
    }

    fn submesh<'a>(s: &'a Scene, name: &str) -> &'a Submesh {
        s.submeshes
            .iter()
            .find(|m| m.name == name)
            .unwrap_or_else(|| panic!("no submesh {name}"))
    }

    fn tris<'a>(s: &'a Scene, m: &Submesh) -> impl Iterator<Item = [u32; 3]> + 'a {
        let r = m.first_index as usize..(m.first_index + m.index_count) as usize;
        s.indices[r].chunks_exact(3).map(|c| [c[0], c[1], c[2]])
    }

    #[test]
    fn triangle_count_is_664() {
        let s = Scene::default_scene();
        assert_eq!(s.triangle_count(), 664);
        assert_eq!(DEFAULT_SCENE_TRIANGLES, 664);
        assert_eq!(s.indices.len() % 3, 0);
        assert!(s.indices.iter().all(|&i| (i as usize) < s.vertices.len()));
        let (v, i, m, mats) = room();
        assert_eq!(i.len() / 3, ROOM_TRIANGLES);
        assert_eq!(m.len(), 5);
        assert_eq!(mats.len(), 5);
        assert!(i.iter().all(|&k| (k as usize) < v.len()));
    }

    #[test]
    fn submeshes_and_materials() {
        let s = Scene::default_scene();
        let names: Vec<_> = s.submeshes.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "floor",
                "ceiling",
                "back",
                "left",
                "right",
                "short_box",
                "tall_box"
            ]
        );
        let mut covered = 0;
        for m in &s.submeshes {
            assert_eq!(m.first_index, covered);
            covered += m.index_count;
            assert!(m.material < s.materials.len());
        }
        assert_eq!(covered as usize, s.indices.len());
        let albedo = |n: &str| s.materials[submesh(&s, n).material].albedo;
        assert_eq!(albedo("left"), RED);
        assert_eq!(albedo("right"), GREEN);
        for n in ["floor", "ceiling", "back", "short_box", "tall_box"] {
            assert_eq!(albedo(n), WHITE);
        }
    }

    #[test]
    fn normals_unit_and_floor_up() {
        let s = Scene::default_scene();
        for v in &s.vertices {
            let n = Vec3::from(v.normal);
            assert!((n.length() - 1.0).abs() < 1e-5, "normal {n}");
        }
        let floor = submesh(&s, "floor");
        for t in tris(&s, floor) {
            for i in t {
                assert_eq!(Vec3::from(s.vertices[i as usize].normal), Vec3::Y);
                assert_eq!(pos(&s, i).y, 0.0);
            }
        }
    }

    /// Every triangle is counter-clockwise seen from the side its vertex normals point to,
    /// and has non-zero area.
    #[test]
    fn winding_matches_normals() {
        let s = Scene::default_scene();
        for m in &s.submeshes {
            for [a, b, c] in tris(&s, m) {
                let geo = (pos(&s, b) - pos(&s, a)).cross(pos(&s, c) - pos(&s, a));
                assert!(geo.length() > 1e-6, "{}: degenerate triangle", m.name);
                let n = Vec3::from(s.vertices[a as usize].normal);
                assert!(geo.normalize().dot(n) > 0.999, "{}: winding", m.name);
            }
        }
    }

    /// Room normals point into the room; box normals point away from the box centre.
    #[test]
    fn normals_face_inwards_and_outwards() {
        let s = Scene::default_scene();
        let room_center = (ROOM_MIN + ROOM_MAX) * 0.5;
        for name in ["floor", "ceiling", "back", "left", "right"] {
            for t in tris(&s, submesh(&s, name)) {
                let p = pos(&s, t[0]);
                let n = Vec3::from(s.vertices[t[0] as usize].normal);
                assert!((room_center - p).dot(n) > 0.0, "{name}");
            }
        }
        for (name, center) in [
            ("short_box", SHORT_BOX_CENTER),
            ("tall_box", TALL_BOX_CENTER),
        ] {
            let m = submesh(&s, name);
            assert_eq!(m.index_count as usize, BOX_TRIANGLES * 3);
            for t in tris(&s, m) {
                let face_center = (pos(&s, t[0]) + pos(&s, t[1]) + pos(&s, t[2])) / 3.0;
                let n = Vec3::from(s.vertices[t[0] as usize].normal);
                assert!((face_center - center).dot(n) > 0.0, "{name}");
            }
        }
    }

    #[test]
    fn boxes_stand_on_floor_inside_room() {
        let s = Scene::default_scene();
        for (name, height) in [("short_box", 0.6), ("tall_box", 1.2)] {
            let m = submesh(&s, name);
            assert!(
                m.bounds_min.y.abs() < 1e-6,
                "{name} min y {}",
                m.bounds_min.y
            );
            assert!((m.bounds_max.y - height).abs() < 1e-6);
            assert!(m.bounds_min.cmpgt(ROOM_MIN - 1e-6).all());
            assert!(m.bounds_max.cmplt(ROOM_MAX + 1e-6).all());
        }
        let (lo, hi) = s.bounds();
        assert!((lo - ROOM_MIN).abs().max_element() < 1e-6);
        assert!((hi - ROOM_MAX).abs().max_element() < 1e-6);
    }

    #[test]
    fn camera_and_light() {
        let s = Scene::default_scene();
        assert_eq!(s.camera.eye, CAMERA_EYE);
        assert_eq!(s.camera.target, CAMERA_TARGET);
        assert_eq!(s.camera.up, CAMERA_UP);
        assert_eq!(s.camera.fov_y_deg, CAMERA_FOV_Y_DEG);
        assert_eq!((s.camera.near, s.camera.far), (CAMERA_NEAR, CAMERA_FAR));
        assert_eq!(s.lights.len(), 1);
        let l = &s.lights[0];
        assert_eq!(l.position, LIGHT_POSITION);
        assert_eq!((l.intensity, l.color), (LIGHT_INTENSITY, LIGHT_COLOR));
        let LightKind::Spot {
            direction,
            inner_deg,
            outer_deg,
        } = l.kind
        else {
            panic!("default light is not a spot light");
        };
        assert!((direction.length() - 1.0).abs() < 1e-6);
        assert!(direction.y < 0.0);
        assert_eq!((inner_deg, outer_deg), (LIGHT_INNER_DEG, LIGHT_OUTER_DEG));
        assert!(0.0 < inner_deg && inner_deg <= outer_deg && outer_deg <= 90.0);
        // The light hits the floor at LIGHT_TARGET.
        let t = -l.position.y / direction.y;
        assert!((l.position + direction * t - LIGHT_TARGET).length() < 1e-5);
    }
}
