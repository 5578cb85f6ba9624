//! A small bounding-volume hierarchy over a triangle soup, for the CPU reference renderers.
//!
//! Build: binned SAH (16 bins per axis, all three axes tried), leaves hold at most
//! [`MAX_LEAF`] triangles, nodes are stored in one flat array (children of an interior node
//! are adjacent). Triangles whose vertices are not finite, whose indices are out of range, or
//! whose area is exactly zero are dropped at build time (they can never be hit).
//!
//! Query: closest hit with Möller–Trumbore. Barycentric bounds are tested inclusively
//! (`u >= 0`, `v >= 0`, `u + v <= 1`) so a ray through an edge shared by two triangles hits
//! at least one of them (no cracks on shared edges of a mesh).

use glam::Vec3;

/// Most triangles in one leaf.
pub const MAX_LEAF: usize = 4;
const BINS: usize = 16;

/// A closest hit: distance along the ray (in units of `|dir|`), the triangle's index in the
/// index buffer the BVH was built from (triangle `k` = indices `3k..3k+3`), and barycentrics:
/// the hit point is `(1 - u - v)·p0 + u·p1 + v·p2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub triangle: u32,
    pub u: f32,
    pub v: f32,
}

#[derive(Clone, Copy, Debug)]
struct Node {
    min: Vec3,
    /// Interior: index of the left child (the right one follows). Leaf: first triangle.
    left_or_first: u32,
    max: Vec3,
    /// 0 for interior nodes, else the number of triangles in the leaf.
    count: u32,
}

/// Triangle in Möller–Trumbore form, stored in leaf order.
#[derive(Clone, Copy, Debug)]
struct Tri {
    p0: Vec3,
    e1: Vec3,
    e2: Vec3,
    /// Index of the triangle in the original index buffer.
    id: u32,
}

#[derive(Clone, Debug)]
pub struct Bvh {
    nodes: Vec<Node>,
    tris: Vec<Tri>,
}

#[derive(Clone, Copy)]
struct Aabb {
    min: Vec3,
    max: Vec3,
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };
    fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }
    fn merge(&mut self, o: &Aabb) {
        self.min = self.min.min(o.min);
        self.max = self.max.max(o.max);
    }
    /// Half the surface area (the SAH only needs ratios); 0 for an empty box.
    fn half_area(&self) -> f32 {
        let d = self.max - self.min;
        if d.x < 0.0 || d.y < 0.0 || d.z < 0.0 {
            0.0
        } else {
            d.x * d.y + d.y * d.z + d.z * d.x
        }
    }
}

/// Per-triangle build record.
#[derive(Clone, Copy)]
struct Prim {
    bounds: Aabb,
    centroid: Vec3,
    tri: u32, // index into `tris` before reordering
}

impl Bvh {
    /// Build over `indices` (u32 triangles) into `positions`. See the module doc for which
    /// triangles are dropped.
    pub fn build(positions: &[Vec3], indices: &[u32]) -> Bvh {
        let mut tris = Vec::with_capacity(indices.len() / 3);
        let mut prims = Vec::with_capacity(indices.len() / 3);
        for (k, t) in indices.chunks_exact(3).enumerate() {
            let get = |i: u32| positions.get(i as usize).copied();
            let (Some(a), Some(b), Some(c)) = (get(t[0]), get(t[1]), get(t[2])) else {
                continue;
            };
            if !(a.is_finite() && b.is_finite() && c.is_finite()) {
                continue;
            }
            let (e1, e2) = (b - a, c - a);
            if e1.cross(e2) == Vec3::ZERO {
                continue; // zero area: never hit
            }
            let mut bounds = Aabb::EMPTY;
            bounds.grow(a);
            bounds.grow(b);
            bounds.grow(c);
            prims.push(Prim {
                bounds,
                centroid: (bounds.min + bounds.max) * 0.5,
                tri: tris.len() as u32,
            });
            tris.push(Tri {
                p0: a,
                e1,
                e2,
                id: k as u32,
            });
        }

        let mut nodes = Vec::with_capacity(2 * prims.len().max(1));
        nodes.push(Node {
            min: Vec3::ZERO,
            left_or_first: 0,
            max: Vec3::ZERO,
            count: 0,
        });
        if prims.is_empty() {
            // Empty root leaf with an inverted box: every query misses.
            nodes[0].min = Vec3::splat(f32::INFINITY);
            nodes[0].max = Vec3::splat(f32::NEG_INFINITY);
            return Bvh {
                nodes,
                tris: Vec::new(),
            };
        }

        // Explicit work stack of (node, first prim, prim count).
        let mut stack = vec![(0usize, 0usize, prims.len())];
        while let Some((node, first, count)) = stack.pop() {
            let range = &mut prims[first..first + count];
            let mut bounds = Aabb::EMPTY;
            let mut cbounds = Aabb::EMPTY;
            for p in range.iter() {
                bounds.merge(&p.bounds);
                cbounds.grow(p.centroid);
            }
            nodes[node].min = bounds.min;
            nodes[node].max = bounds.max;
            if count <= MAX_LEAF {
                nodes[node].left_or_first = first as u32;
                nodes[node].count = count as u32;
                continue;
            }
            let mid = split(range, &cbounds);
            let left = nodes.len();
            for _ in 0..2 {
                nodes.push(Node {
                    min: Vec3::ZERO,
                    left_or_first: 0,
                    max: Vec3::ZERO,
                    count: 0,
                });
            }
            nodes[node].left_or_first = left as u32;
            nodes[node].count = 0;
            stack.push((left, first, mid));
            stack.push((left + 1, first + mid, count - mid));
        }

        let tris = prims.iter().map(|p| tris[p.tri as usize]).collect();
        Bvh { nodes, tris }
    }

    /// Build over a scene's triangles (world-space vertex positions).
    pub fn from_scene(scene: &crate::scene::Scene) -> Bvh {
        let positions: Vec<Vec3> = scene.vertices.iter().map(|v| Vec3::from(v.pos)).collect();
        Bvh::build(&positions, &scene.indices)
    }

    /// Number of triangles kept (degenerate ones dropped).
    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }

    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// 1 / `dir` per component for the slab test, or `None` when no hit is possible (an
    /// empty tree, a NaN or empty interval). Zero direction components become tiny ones
    /// of the same sign, so the slab test never computes 0 · ∞ (NaN) for rays lying in a
    /// box face.
    fn inverse_direction(&self, dir: Vec3, t_min: f32, t_max: f32) -> Option<Vec3> {
        if self.tris.is_empty() || t_max.is_nan() || t_min.is_nan() || t_max <= t_min {
            return None;
        }
        let safe = |d: f32| {
            if d.abs() < 1e-30 {
                1e-30f32.copysign(d)
            } else {
                d
            }
        };
        Some(Vec3::new(
            1.0 / safe(dir.x),
            1.0 / safe(dir.y),
            1.0 / safe(dir.z),
        ))
    }

    /// Closest hit with `t_min < t < t_max` (t in units of `|dir|`), or None.
    pub fn intersect(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<Hit> {
        let inv = self.inverse_direction(dir, t_min, t_max)?;
        let mut best: Option<Hit> = None;
        let mut t_far = t_max;
        let mut stack = [0u32; 64];
        let mut sp = 0usize;
        let mut node = &self.nodes[0];
        slab(node, origin, inv, t_min, t_far)?;
        loop {
            if node.count > 0 {
                let first = node.left_or_first as usize;
                for tri in &self.tris[first..first + node.count as usize] {
                    if let Some((t, u, v)) = intersect_tri(tri, origin, dir, t_min, t_far) {
                        t_far = t;
                        best = Some(Hit {
                            t,
                            triangle: tri.id,
                            u,
                            v,
                        });
                    }
                }
            } else {
                let l = node.left_or_first as usize;
                let (a, b) = (&self.nodes[l], &self.nodes[l + 1]);
                let ta = slab(a, origin, inv, t_min, t_far);
                let tb = slab(b, origin, inv, t_min, t_far);
                match (ta, tb) {
                    (Some(x), Some(y)) => {
                        let (near, far_idx) = if x <= y {
                            (a, l as u32 + 1)
                        } else {
                            (b, l as u32)
                        };
                        if sp < stack.len() {
                            stack[sp] = far_idx;
                            sp += 1;
                            node = near;
                            continue;
                        }
                        // Stack full (only for pathologically deep trees): search the far
                        // subtree right away by recursion instead of deferring it.
                        if let Some(h) =
                            self.intersect_from(far_idx, origin, dir, inv, t_min, t_far)
                        {
                            t_far = h.t;
                            best = Some(h);
                        }
                        node = near;
                        continue;
                    }
                    (Some(_), None) => {
                        node = a;
                        continue;
                    }
                    (None, Some(_)) => {
                        node = b;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop the next node still in range.
            loop {
                if sp == 0 {
                    return best;
                }
                sp -= 1;
                let n = &self.nodes[stack[sp] as usize];
                if slab(n, origin, inv, t_min, t_far).is_some() {
                    node = n;
                    break;
                }
            }
        }
    }

    /// Recursive closest hit below one node (only used when the traversal stack overflows).
    fn intersect_from(
        &self,
        idx: u32,
        origin: Vec3,
        dir: Vec3,
        inv: Vec3,
        t_min: f32,
        t_max: f32,
    ) -> Option<Hit> {
        let node = &self.nodes[idx as usize];
        slab(node, origin, inv, t_min, t_max)?;
        if node.count > 0 {
            let first = node.left_or_first as usize;
            let mut best = None;
            let mut t_far = t_max;
            for tri in &self.tris[first..first + node.count as usize] {
                if let Some((t, u, v)) = intersect_tri(tri, origin, dir, t_min, t_far) {
                    t_far = t;
                    best = Some(Hit {
                        t,
                        triangle: tri.id,
                        u,
                        v,
                    });
                }
            }
            return best;
        }
        let l = node.left_or_first;
        let a = self.intersect_from(l, origin, dir, inv, t_min, t_max);
        let t_far = a.map_or(t_max, |h| h.t);
        self.intersect_from(l + 1, origin, dir, inv, t_min, t_far)
            .or(a)
    }

    /// Distance to the closest hit with `t_min < t < t_max`. (Ambient occlusion with a
    /// distance falloff needs the closest distance, so this is `intersect` without the
    /// barycentrics, not an any-hit query.)
    pub fn occluded(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<f32> {
        self.intersect(origin, dir, t_min, t_max).map(|h| h.t)
    }

    /// Whether any triangle is hit with `t_min < t < t_max` (shadow rays): the traversal
    /// stops at the first hit found, in no particular order, so it is cheaper than
    /// [`Bvh::intersect`].
    pub fn any_hit(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> bool {
        let Some(inv) = self.inverse_direction(dir, t_min, t_max) else {
            return false;
        };
        // An explicit stack; a tree deeper than it (pathological) falls back to the
        // closest-hit query, which handles any depth.
        let mut stack = [0u32; 64];
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let node = &self.nodes[stack[sp] as usize];
            if slab(node, origin, inv, t_min, t_max).is_none() {
                continue;
            }
            if node.count > 0 {
                let first = node.left_or_first as usize;
                let tris = &self.tris[first..first + node.count as usize];
                if tris
                    .iter()
                    .any(|tri| intersect_tri(tri, origin, dir, t_min, t_max).is_some())
                {
                    return true;
                }
            } else {
                if sp + 2 > stack.len() {
                    return self.intersect(origin, dir, t_min, t_max).is_some();
                }
                stack[sp] = node.left_or_first;
                stack[sp + 1] = node.left_or_first + 1;
                sp += 2;
            }
        }
        false
    }

    /// Closest hit by testing every triangle (for tests and debugging).
    pub fn intersect_brute_force(
        &self,
        origin: Vec3,
        dir: Vec3,
        t_min: f32,
        t_max: f32,
    ) -> Option<Hit> {
        let mut best = None;
        let mut t_far = t_max;
        for tri in &self.tris {
            if let Some((t, u, v)) = intersect_tri(tri, origin, dir, t_min, t_far) {
                t_far = t;
                best = Some(Hit {
                    t,
                    triangle: tri.id,
                    u,
                    v,
                });
            }
        }
        best
    }
}

/// Partition `range` in place and return the size of the left part (in 1..len).
fn split(range: &mut [Prim], cbounds: &Aabb) -> usize {
    let n = range.len();
    let extent = cbounds.max - cbounds.min;
    let mut best: Option<(f32, usize, usize)> = None; // (cost, axis, bins on the left)
    for axis in 0..3 {
        let ext = extent[axis];
        if ext.is_nan() || ext <= 0.0 {
            continue;
        }
        let scale = BINS as f32 / ext;
        let mut counts = [0usize; BINS];
        let mut boxes = [Aabb::EMPTY; BINS];
        for p in range.iter() {
            let b = bin_of(p.centroid[axis], cbounds.min[axis], scale);
            counts[b] += 1;
            boxes[b].merge(&p.bounds);
        }
        // Sweep from the right to get the right-side areas/counts.
        let mut right_area = [0f32; BINS];
        let mut right_count = [0usize; BINS];
        let mut acc = Aabb::EMPTY;
        let mut c = 0;
        for i in (1..BINS).rev() {
            acc.merge(&boxes[i]);
            c += counts[i];
            right_area[i] = acc.half_area();
            right_count[i] = c;
        }
        let mut acc = Aabb::EMPTY;
        let mut c = 0;
        for i in 0..BINS - 1 {
            acc.merge(&boxes[i]);
            c += counts[i];
            let rc = right_count[i + 1];
            if c == 0 || rc == 0 {
                continue;
            }
            let cost = acc.half_area() * c as f32 + right_area[i + 1] * rc as f32;
            if best.is_none_or(|(bc, _, _)| cost < bc) {
                best = Some((cost, axis, i + 1));
            }
        }
    }
    let mid = match best {
        Some((_, axis, left_bins)) => {
            let scale = BINS as f32 / extent[axis];
            let lo = cbounds.min[axis];
            partition(range, |p| bin_of(p.centroid[axis], lo, scale) < left_bins)
        }
        None => 0,
    };
    if mid == 0 || mid == n {
        // All centroids coincide (or binning failed): split by count along the widest axis.
        let axis = extent.max_position();
        range.sort_unstable_by(|a, b| a.centroid[axis].total_cmp(&b.centroid[axis]));
        n / 2
    } else {
        mid
    }
}

fn bin_of(c: f32, lo: f32, scale: f32) -> usize {
    let b = ((c - lo) * scale) as usize; // saturating cast: NaN/negative → 0
    b.min(BINS - 1)
}

fn partition(range: &mut [Prim], pred: impl Fn(&Prim) -> bool) -> usize {
    let mut i = 0;
    for j in 0..range.len() {
        if pred(&range[j]) {
            range.swap(i, j);
            i += 1;
        }
    }
    i
}

/// Entry distance of the ray into the node's box if it overlaps (t_min, t_max).
///
/// Per axis the entry plane is the box's low one for a positive direction and its high
/// one for a negative direction, so the planes need no sorting, and the comparisons are
/// plain ones (single instructions) rather than NaN-aware `min`/`max`: no NaN can arise,
/// because `inv` is finite (the callers replace zero direction components) and the boxes
/// are built from finite vertices only.
#[inline]
fn slab(node: &Node, origin: Vec3, inv: Vec3, t_min: f32, t_max: f32) -> Option<f32> {
    #[inline(always)]
    fn axis(lo: f32, hi: f32, o: f32, inv: f32) -> (f32, f32) {
        let (enter, exit) = if inv >= 0.0 { (lo, hi) } else { (hi, lo) };
        ((enter - o) * inv, (exit - o) * inv)
    }
    #[inline(always)]
    fn max(a: f32, b: f32) -> f32 {
        if a > b {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn min(a: f32, b: f32) -> f32 {
        if a < b {
            a
        } else {
            b
        }
    }
    let (nx, fx) = axis(node.min.x, node.max.x, origin.x, inv.x);
    let (ny, fy) = axis(node.min.y, node.max.y, origin.y, inv.y);
    let (nz, fz) = axis(node.min.z, node.max.z, origin.z, inv.z);
    let near = max(max(nx, ny), max(nz, t_min));
    let far = min(min(fx, fy), min(fz, t_max));
    (near <= far).then_some(near)
}

/// Möller–Trumbore; returns (t, u, v) for `t_min < t < t_max`.
#[inline]
fn intersect_tri(tri: &Tri, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<(f32, f32, f32)> {
    let p = d.cross(tri.e2);
    let det = tri.e1.dot(p);
    if det == 0.0 || !det.is_finite() {
        return None; // ray parallel to the plane
    }
    let inv_det = 1.0 / det;
    let s = o - tri.p0;
    let u = s.dot(p) * inv_det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(tri.e1);
    let v = d.dot(q) * inv_det;
    if !(v >= 0.0 && u + v <= 1.0) {
        return None;
    }
    let t = tri.e2.dot(q) * inv_det;
    (t > t_min && t < t_max).then_some((t, u, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tiny deterministic generator for the tests.
    struct Lcg(u64);
    impl Lcg {
        fn f(&mut self) -> f32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 40) as f32) / (1u64 << 24) as f32
        }
        fn v(&mut self, lo: f32, hi: f32) -> Vec3 {
            Vec3::new(
                lo + (hi - lo) * self.f(),
                lo + (hi - lo) * self.f(),
                lo + (hi - lo) * self.f(),
            )
        }
    }

    fn random_soup(rng: &mut Lcg, n: usize, size: f32) -> (Vec<Vec3>, Vec<u32>) {
        let mut pos = Vec::new();
        for _ in 0..n {
            let c = rng.v(-10.0, 10.0);
            for _ in 0..3 {
                pos.push(c + rng.v(-size, size));
            }
        }
        let idx = (0..pos.len() as u32).collect();
        (pos, idx)
    }

    /// Every kept triangle appears in exactly one leaf, leaves hold ≤ MAX_LEAF triangles,
    /// and each node's box contains its children.
    fn check_structure(bvh: &Bvh) {
        let mut seen = vec![0u32; bvh.tris.len()];
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let n = &bvh.nodes[i];
            if n.count > 0 {
                assert!(n.count as usize <= MAX_LEAF);
                for k in n.left_or_first..n.left_or_first + n.count {
                    seen[k as usize] += 1;
                    let t = &bvh.tris[k as usize];
                    for p in [t.p0, t.p0 + t.e1, t.p0 + t.e2] {
                        assert!(p.cmpge(n.min - 1e-3).all() && p.cmple(n.max + 1e-3).all());
                    }
                }
            } else {
                let l = n.left_or_first as usize;
                for c in [l, l + 1] {
                    assert!(bvh.nodes[c].min.cmpge(n.min).all());
                    assert!(bvh.nodes[c].max.cmple(n.max).all());
                    stack.push(c);
                }
            }
        }
        assert!(
            seen.iter().all(|&s| s == 1),
            "each triangle in exactly one leaf"
        );
    }

    #[test]
    fn bvh_matches_brute_force_closest_hit() {
        let mut rng = Lcg(7);
        let (pos, idx) = random_soup(&mut rng, 400, 2.0);
        let bvh = Bvh::build(&pos, &idx);
        assert_eq!(bvh.triangle_count(), 400);
        check_structure(&bvh);
        let mut hits = 0;
        for _ in 0..5000 {
            let o = rng.v(-15.0, 15.0);
            let target = rng.v(-10.0, 10.0);
            let d = (target - o).normalize();
            let a = bvh.intersect(o, d, 0.0, f32::INFINITY);
            let b = bvh.intersect_brute_force(o, d, 0.0, f32::INFINITY);
            match (a, b) {
                (Some(a), Some(b)) => {
                    hits += 1;
                    assert!((a.t - b.t).abs() <= 1e-5, "t {} vs {}", a.t, b.t);
                    if a.triangle != b.triangle {
                        // Only allowed for a tie in t.
                        assert!((a.t - b.t).abs() <= 1e-6);
                    }
                    assert_eq!(bvh.occluded(o, d, 0.0, f32::INFINITY), Some(a.t));
                }
                (None, None) => {}
                _ => panic!("bvh {a:?} vs brute force {b:?}"),
            }
        }
        assert!(hits > 1000, "test rays should mostly hit ({hits})");
    }

    #[test]
    fn bvh_respects_t_range() {
        let mut rng = Lcg(11);
        let (pos, idx) = random_soup(&mut rng, 200, 2.0);
        let bvh = Bvh::build(&pos, &idx);
        for _ in 0..2000 {
            let o = rng.v(-15.0, 15.0);
            let d = (rng.v(-10.0, 10.0) - o).normalize();
            let (t0, t1) = (5.0 * rng.f(), 5.0 + 20.0 * rng.f());
            let a = bvh.intersect(o, d, t0, t1);
            let b = bvh.intersect_brute_force(o, d, t0, t1);
            assert_eq!(a.map(|h| h.t), b.map(|h| h.t));
            // The shadow-ray query agrees with the closest-hit one on every range.
            assert_eq!(bvh.any_hit(o, d, t0, t1), a.is_some());
            if let Some(h) = a {
                assert!(h.t > t0 && h.t < t1);
            }
        }
    }

    #[test]
    fn bvh_degenerate_and_empty_input() {
        // Zero-area triangles (repeated vertex, collinear), out-of-range indices, a NaN
        // vertex, and one real triangle.
        let pos = vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::splat(f32::NAN),
        ];
        let idx = vec![0, 0, 1, 0, 1, 3, 0, 1, 9, 0, 1, 4, 0, 1, 2];
        let bvh = Bvh::build(&pos, &idx);
        assert_eq!(bvh.triangle_count(), 1);
        let h = bvh
            .intersect(Vec3::new(0.25, 0.25, 1.0), -Vec3::Z, 0.0, 10.0)
            .unwrap();
        assert_eq!(h.triangle, 4);
        assert!((h.t - 1.0).abs() < 1e-6);
        assert!((h.u - 0.25).abs() < 1e-6 && (h.v - 0.25).abs() < 1e-6);
        // Rays along a box face / axis-aligned directions with zero components.
        assert!(bvh
            .intersect(Vec3::new(-1.0, 0.0, 0.0), Vec3::X, 0.0, 10.0)
            .is_none());
        assert!(bvh.intersect(Vec3::ZERO, Vec3::ZERO, 0.0, 10.0).is_none());

        let empty = Bvh::build(&[], &[]);
        assert_eq!(empty.triangle_count(), 0);
        assert!(empty.intersect(Vec3::ZERO, Vec3::X, 0.0, 1e30).is_none());

        // Many triangles with identical centroids still split into ≤ 4-triangle leaves.
        let mut pos = Vec::new();
        for k in 0..50 {
            let s = 1.0 + k as f32;
            pos.extend([
                Vec3::new(-s, -s, 0.0),
                Vec3::new(s, -s, 0.0),
                Vec3::new(0.0, 2.0 * s, 0.0),
            ]);
        }
        let idx: Vec<u32> = (0..pos.len() as u32).collect();
        let bvh = Bvh::build(&pos, &idx);
        check_structure(&bvh);
        let h = bvh
            .intersect(Vec3::new(0.0, 0.0, 1.0), -Vec3::Z, 0.0, 10.0)
            .unwrap();
        assert!((h.t - 1.0).abs() < 1e-6);
    }

    #[test]
    fn bvh_shared_edge_has_no_crack() {
        // A quad split along its diagonal; rays exactly through the diagonal must hit.
        let pos = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let bvh = Bvh::build(&pos, &[0, 1, 2, 0, 2, 3]);
        for k in 1..100 {
            let s = k as f32 / 100.0;
            let o = Vec3::new(s, s, 1.0);
            assert!(
                bvh.intersect(o, -Vec3::Z, 0.0, 2.0).is_some(),
                "crack at {s}"
            );
        }
    }

    #[test]
    fn bvh_builds_100k_triangles() {
        let mut rng = Lcg(3);
        let (pos, idx) = random_soup(&mut rng, 100_000, 0.1);
        let start = std::time::Instant::now();
        let bvh = Bvh::build(&pos, &idx);
        let secs = start.elapsed().as_secs_f64();
        eprintln!(
            "BVH build: 100k triangles, {} nodes, {:.3} s",
            bvh.node_count(),
            secs
        );
        check_structure(&bvh);
        assert_eq!(bvh.triangle_count(), 100_000);
    }
}
