//! A bounding volume hierarchy over [`Primitive`]s: built once per world with a surface
//! area heuristic, traversed front to back with a fixed stack. Measured faster than a
//! parry query pipeline for the few hundred boxes and cylinders of a furnished room
//! (see `benches/camera.rs`), because the hot loop runs over two flat arrays.

use super::primitive::{Primitive, T_EPSILON};
use glam::{Mat3A, Vec3A};

/// Leaves hold at most this many primitives.
const MAX_LEAF: usize = 4;
/// Traversal stack depth; a SAH tree over a building stays far below it.
const STACK: usize = 64;

#[derive(Debug, Clone, Copy)]
struct Node {
    min: Vec3A,
    max: Vec3A,
    /// Internal: index of the left child (the right child follows). Leaf: first primitive.
    left_or_first: u32,
    /// 0 for internal nodes, else the number of primitives in the leaf.
    count: u32,
}

/// The hierarchy; primitives are reordered into leaf order and kept here.
#[derive(Debug, Clone, Default)]
pub(crate) struct Bvh {
    nodes: Vec<Node>,
    /// Primitives in leaf order.
    pub prims: Vec<Primitive>,
    /// For each primitive in leaf order, the index it had in the input.
    pub original: Vec<u32>,
}

fn area(min: Vec3A, max: Vec3A) -> f32 {
    let e = (max - min).max(Vec3A::ZERO);
    e.x * e.y + e.y * e.z + e.z * e.x
}

impl Bvh {
    /// Builds over `prims` (any order).
    pub fn build(prims: &[Primitive]) -> Self {
        let bounds: Vec<(Vec3A, Vec3A)> = prims.iter().map(Primitive::bounds).collect();
        let mut order: Vec<u32> = (0..prims.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * prims.len().max(1));
        nodes.push(Node {
            min: Vec3A::ZERO,
            max: Vec3A::ZERO,
            left_or_first: 0,
            count: 0,
        });
        if !prims.is_empty() {
            Self::split(&mut nodes, 0, &bounds, &mut order, 0);
        }
        Self {
            nodes,
            prims: order.iter().map(|&i| prims[i as usize]).collect(),
            original: order,
        }
    }

    fn split(
        nodes: &mut Vec<Node>,
        node: usize,
        bounds: &[(Vec3A, Vec3A)],
        order: &mut [u32],
        first: usize,
    ) {
        let (mut min, mut max) = (Vec3A::splat(f32::MAX), Vec3A::splat(f32::MIN));
        for &i in order.iter() {
            min = min.min(bounds[i as usize].0);
            max = max.max(bounds[i as usize].1);
        }
        nodes[node].min = min;
        nodes[node].max = max;
        let n = order.len();
        let leaf = |nodes: &mut Vec<Node>| {
            nodes[node].left_or_first = first as u32;
            nodes[node].count = n as u32;
        };
        if n <= MAX_LEAF {
            leaf(nodes);
            return;
        }
        // SAH sweep along each axis over centroid-sorted primitives.
        let centroid = |i: u32| (bounds[i as usize].0 + bounds[i as usize].1) * 0.5;
        let mut best = (f32::INFINITY, 0usize, 0usize);
        let mut right_area = vec![0.0f32; n];
        for axis in 0..3 {
            order.sort_by(|&a, &b| centroid(a)[axis].total_cmp(&centroid(b)[axis]));
            let (mut lo, mut hi) = (Vec3A::splat(f32::MAX), Vec3A::splat(f32::MIN));
            for k in (1..n).rev() {
                let b = bounds[order[k] as usize];
                lo = lo.min(b.0);
                hi = hi.max(b.1);
                right_area[k] = area(lo, hi);
            }
            let (mut lo, mut hi) = (Vec3A::splat(f32::MAX), Vec3A::splat(f32::MIN));
            for k in 1..n {
                let b = bounds[order[k - 1] as usize];
                lo = lo.min(b.0);
                hi = hi.max(b.1);
                let cost = area(lo, hi) * k as f32 + right_area[k] * (n - k) as f32;
                if cost < best.0 {
                    best = (cost, axis, k);
                }
            }
        }
        let leaf_cost = area(min, max) * n as f32;
        // Traversing two children costs about as much as testing one primitive.
        if best.0 + area(min, max) >= leaf_cost {
            leaf(nodes);
            return;
        }
        let (_, axis, k) = best;
        order.sort_by(|&a, &b| centroid(a)[axis].total_cmp(&centroid(b)[axis]));
        let left = nodes.len();
        let blank = nodes[node];
        nodes.push(blank);
        nodes.push(blank);
        nodes[node].left_or_first = left as u32;
        nodes[node].count = 0;
        let (l, r) = order.split_at_mut(k);
        Self::split(nodes, left, bounds, l, first);
        Self::split(nodes, left + 1, bounds, r, first + k);
    }

    /// Entry distance of a ray into a node's box, or +inf on a miss or beyond `t_max`.
    #[inline(always)]
    fn enter(node: &Node, o: Vec3A, inv_d: Vec3A, t_max: f32) -> f32 {
        let t1 = (node.min - o) * inv_d;
        let t2 = (node.max - o) * inv_d;
        let t_near = t1.min(t2).max_element().max(0.0);
        let t_far = t1.max(t2).min_element().min(t_max);
        if t_near <= t_far {
            t_near
        } else {
            f32::INFINITY
        }
    }

    /// The nearest hit of `o + t d` closer than `t_max`: (t, primitive index in leaf order).
    #[inline]
    pub fn cast(&self, o: Vec3A, d: Vec3A, mut t_max: f32) -> Option<(f32, u32)> {
        if self.prims.is_empty() {
            return None;
        }
        let inv_d = d.recip();
        let mut stack = [0u32; STACK];
        let mut top = 0usize;
        let mut best = None;
        let mut node = &self.nodes[0];
        if Self::enter(node, o, inv_d, t_max) == f32::INFINITY {
            return None;
        }
        loop {
            if node.count > 0 {
                let first = node.left_or_first as usize;
                for (k, p) in self.prims[first..first + node.count as usize]
                    .iter()
                    .enumerate()
                {
                    if let Some(t) = p.intersect(o, d, t_max) {
                        t_max = t;
                        best = Some((t, (first + k) as u32));
                    }
                }
            } else {
                let l = node.left_or_first as usize;
                let (a, b) = (&self.nodes[l], &self.nodes[l + 1]);
                let (ta, tb) = (
                    Self::enter(a, o, inv_d, t_max),
                    Self::enter(b, o, inv_d, t_max),
                );
                let (near, far, t_near, t_far) = if ta <= tb {
                    (l, l + 1, ta, tb)
                } else {
                    (l + 1, l, tb, ta)
                };
                if t_near != f32::INFINITY {
                    if t_far != f32::INFINITY && top < STACK {
                        stack[top] = far as u32;
                        top += 1;
                    }
                    node = &self.nodes[near];
                    continue;
                }
            }
            // Pop, skipping nodes that the current best hit already beats.
            loop {
                if top == 0 {
                    return best;
                }
                top -= 1;
                let n = &self.nodes[stack[top] as usize];
                if Self::enter(n, o, inv_d, t_max) != f32::INFINITY {
                    node = n;
                    break;
                }
            }
        }
    }
}

/// A primitive moved into the frame of one fixed ray origin: everything of its ray test
/// that does not depend on the ray's direction is computed once per frame, which leaves
/// one matrix-vector product and one slab test per cuboid and ray.
#[derive(Debug, Clone, Copy)]
struct RelPrim {
    /// local_from_map rotation.
    m: Mat3A,
    /// Cuboid: `-half - lo`, the near slab planes relative to the origin in the local
    /// frame `lo`. Cylinder: `(lo.x, lo.y, lo.x² + lo.y² - r²)`.
    a: Vec3A,
    /// Cuboid: `half - lo`. Cylinder: `(-h.z - lo.z, h.z - lo.z, 1 if |lo.z| > h.z else 0)`.
    b: Vec3A,
    is_cylinder: bool,
}

impl RelPrim {
    fn new(p: &Primitive, o: Vec3A) -> Self {
        let lo = p.local_from_map * (o - p.center);
        let h = p.half;
        if p.is_cylinder {
            let c = lo.x * lo.x + lo.y * lo.y - h.x * h.x;
            Self {
                m: p.local_from_map,
                a: Vec3A::new(lo.x, lo.y, c),
                b: Vec3A::new(
                    -h.z - lo.z,
                    h.z - lo.z,
                    if lo.z.abs() > h.z { 1.0 } else { 0.0 },
                ),
                is_cylinder: true,
            }
        } else {
            Self {
                m: p.local_from_map,
                a: -h - lo,
                b: h - lo,
                is_cylinder: false,
            }
        }
    }

    /// The same test as [`Primitive::intersect`] (bit for bit) for a ray from the origin.
    #[inline(always)]
    fn intersect(&self, d: Vec3A, t_max: f32) -> Option<f32> {
        let ld = self.m * d;
        if !self.is_cylinder {
            let inv = ld.recip();
            let t1 = self.a * inv;
            let t2 = self.b * inv;
            let t_near = t1.min(t2).max_element();
            let t_far = t1.max(t2).min_element();
            return (t_near <= t_far && t_near > T_EPSILON && t_near < t_max).then_some(t_near);
        }
        let (lx, ly, c) = (self.a.x, self.a.y, self.a.z);
        let a = ld.x * ld.x + ld.y * ld.y;
        let b = lx * ld.x + ly * ld.y;
        let (mut t_near, mut t_far) = if a > 1e-12 {
            let disc = b * b - a * c;
            if disc < 0.0 {
                return None;
            }
            let s = disc.sqrt();
            ((-b - s) / a, (-b + s) / a)
        } else if c <= 0.0 {
            (f32::NEG_INFINITY, f32::INFINITY)
        } else {
            return None;
        };
        if ld.z.abs() > 1e-12 {
            let inv = 1.0 / ld.z;
            let z1 = self.b.x * inv;
            let z2 = self.b.y * inv;
            t_near = t_near.max(z1.min(z2));
            t_far = t_far.min(z1.max(z2));
        } else if self.b.z > 0.0 {
            return None;
        }
        (t_near <= t_far && t_near > T_EPSILON && t_near < t_max).then_some(t_near)
    }
}

/// The hierarchy seen from one ray origin (a camera centre): node boxes and primitives
/// shifted so that the origin is zero. Built per frame in O(primitives), it takes the
/// per-ray subtractions and the primitives' origin transforms out of the hot loop.
pub(crate) struct OriginBvh {
    nodes: Vec<Node>,
    prims: Vec<RelPrim>,
    /// Each primitive's map-aligned bounds, origin-relative (for [`OriginBvh::gather`]).
    bounds: Vec<(Vec3A, Vec3A)>,
}

/// The cone of directions spanned by a bundle of rays from the origin (a tile of pixels),
/// as four inward plane normals through the origin: a direction is inside when it is on
/// the inner side of all four.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RayCone {
    normals: [Vec3A; 4],
}

impl RayCone {
    /// The cone through four corner directions given in order around it (a convex
    /// quadrilateral seen from the origin, narrower than a half-space).
    pub fn new(corners: [Vec3A; 4]) -> Self {
        let centre = corners[0] + corners[1] + corners[2] + corners[3];
        let normals = std::array::from_fn(|i| {
            let n = corners[i].cross(corners[(i + 1) % 4]);
            if n.dot(centre) < 0.0 { -n } else { n }
        });
        Self { normals }
    }

    /// Whether the box `[min, max]` (origin-relative) may hold points inside the cone:
    /// false only when the whole box is outside one of the planes.
    #[inline(always)]
    fn meets(&self, min: Vec3A, max: Vec3A) -> bool {
        self.normals.iter().all(|&n| {
            // The box corner furthest along n.
            let p = Vec3A::select(n.cmpge(Vec3A::ZERO), max, min);
            n.dot(p) >= 0.0
        })
    }
}

/// Squared distance from the origin to the box `[min, max]` (0 inside it).
#[inline(always)]
fn squared_distance(min: Vec3A, max: Vec3A) -> f32 {
    let gap = min.max(-max).max(Vec3A::ZERO);
    gap.length_squared()
}

impl Bvh {
    /// The hierarchy relative to the origin `o` for casting many rays from it.
    pub fn seen_from(&self, o: Vec3A) -> OriginBvh {
        OriginBvh {
            nodes: self
                .nodes
                .iter()
                .map(|n| Node {
                    min: n.min - o,
                    max: n.max - o,
                    ..*n
                })
                .collect(),
            prims: self.prims.iter().map(|p| RelPrim::new(p, o)).collect(),
            bounds: self
                .prims
                .iter()
                .map(|p| {
                    let (lo, hi) = p.bounds();
                    (lo - o, hi - o)
                })
                .collect(),
        }
    }
}

// The per-ray walk: rendering casts through tile candidates instead; this is the
// reference they are tested against.
#[cfg(test)]
impl OriginBvh {
    /// Entry distance into a node's (origin-relative) box, or +inf on a miss or beyond
    /// `t_max`.
    #[inline(always)]
    fn enter(node: &Node, inv_d: Vec3A, t_max: f32) -> f32 {
        let t1 = node.min * inv_d;
        let t2 = node.max * inv_d;
        let t_near = t1.min(t2).max_element().max(0.0);
        let t_far = t1.max(t2).min_element().min(t_max);
        if t_near <= t_far {
            t_near
        } else {
            f32::INFINITY
        }
    }

    /// The nearest hit along `d` from the origin closer than `t_max`: (t, primitive index
    /// in leaf order). The same answer as [`Bvh::cast`] from that origin.
    #[inline]
    pub fn cast(&self, d: Vec3A, mut t_max: f32) -> Option<(f32, u32)> {
        if self.prims.is_empty() {
            return None;
        }
        let inv_d = d.recip();
        let mut stack = [0u32; STACK];
        let mut top = 0usize;
        let mut best = None;
        let mut node = &self.nodes[0];
        if Self::enter(node, inv_d, t_max) == f32::INFINITY {
            return None;
        }
        loop {
            if node.count > 0 {
                let first = node.left_or_first as usize;
                let last = first + node.count as usize;
                for (k, p) in self.prims[first..last].iter().enumerate() {
                    if let Some(t) = p.intersect(d, t_max) {
                        t_max = t;
                        best = Some((t, (first + k) as u32));
                    }
                }
            } else {
                let l = node.left_or_first as usize;
                let (a, b) = (&self.nodes[l], &self.nodes[l + 1]);
                let (ta, tb) = (Self::enter(a, inv_d, t_max), Self::enter(b, inv_d, t_max));
                let (near, far, t_near, t_far) = if ta <= tb {
                    (l, l + 1, ta, tb)
                } else {
                    (l + 1, l, tb, ta)
                };
                if t_near != f32::INFINITY {
                    if t_far != f32::INFINITY && top < STACK {
                        stack[top] = far as u32;
                        top += 1;
                    }
                    node = &self.nodes[near];
                    continue;
                }
            }
            loop {
                if top == 0 {
                    return best;
                }
                top -= 1;
                let n = &self.nodes[stack[top] as usize];
                if Self::enter(n, inv_d, t_max) != f32::INFINITY {
                    node = n;
                    break;
                }
            }
        }
    }
}

/// The primitives that rays inside one [`RayCone`] can hit, nearest box first, as
/// (squared distance to the primitive's box, primitive index in leaf order). Gathered once
/// per tile of pixels, it replaces the hierarchy walk of every ray in the tile by a short
/// list that each ray leaves as soon as the next box is beyond its hit.
#[derive(Debug, Default)]
pub(crate) struct Candidates(Vec<(f32, u32)>);

impl OriginBvh {
    /// Fills `out` with the primitives whose boxes meet `cone`.
    pub fn gather(&self, cone: &RayCone, out: &mut Candidates) {
        out.0.clear();
        if self.prims.is_empty() {
            return;
        }
        let mut stack = [0u32; STACK];
        let mut top = 0usize;
        let mut node = 0u32;
        loop {
            let n = &self.nodes[node as usize];
            if cone.meets(n.min, n.max) {
                if n.count > 0 {
                    let first = n.left_or_first as usize;
                    for i in first..first + n.count as usize {
                        let (lo, hi) = self.bounds[i];
                        if cone.meets(lo, hi) {
                            out.0.push((squared_distance(lo, hi), i as u32));
                        }
                    }
                } else {
                    if top < STACK {
                        stack[top] = n.left_or_first + 1;
                        top += 1;
                    }
                    node = n.left_or_first;
                    continue;
                }
            }
            if top == 0 {
                break;
            }
            top -= 1;
            node = stack[top];
        }
        out.0.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    }

    /// The nearest hit along `d` (a direction inside the cone `candidates` were gathered
    /// for) closer than `t_max`: the same answer as [`OriginBvh::cast`].
    #[inline]
    pub fn cast_among(
        &self,
        candidates: &Candidates,
        d: Vec3A,
        mut t_max: f32,
    ) -> Option<(f32, u32)> {
        let dd = d.length_squared();
        let mut best = None;
        for &(d2, i) in &candidates.0 {
            // Hits are at distance t |d|; boxes are sorted by their distance.
            if d2 > t_max * t_max * dd {
                break;
            }
            if let Some(t) = self.prims[i as usize].intersect(d, t_max) {
                t_max = t;
                best = Some((t, i));
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::frames::RigidTransform;
    use glam::Vec3;

    #[test]
    fn agrees_with_brute_force() {
        let mut prims = Vec::new();
        for i in 0..60 {
            let f = i as f32;
            prims.push(Primitive::new(
                &RigidTransform::from_yaw_translation(
                    f * 0.37,
                    Vec3::new((f * 1.7) % 9.0, (f * 2.3) % 7.0, (f * 0.31) % 2.0),
                ),
                Vec3::new(0.2 + (f % 3.0) * 0.1, 0.15, 0.3),
                i % 3 == 0,
            ));
        }
        let bvh = Bvh::build(&prims);
        let o = Vec3A::new(4.0, 3.0, 1.0);
        for k in 0..500 {
            let a = k as f32 * 0.0125 * std::f32::consts::TAU;
            let d = Vec3A::new(a.cos(), a.sin(), ((k % 7) as f32 - 3.0) * 0.1);
            let brute = prims
                .iter()
                .enumerate()
                .filter_map(|(i, p)| p.intersect(o, d, 100.0).map(|t| (t, i as u32)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let got = bvh
                .cast(o, d, 100.0)
                .map(|(t, i)| (t, bvh.original[i as usize]));
            match (brute, got) {
                (None, None) => {}
                (Some(a), Some(b)) => {
                    assert!((a.0 - b.0).abs() < 1e-5, "ray {k}: {a:?} vs {b:?}");
                }
                other => panic!("ray {k}: {other:?}"),
            }
        }
    }

    /// `n` boxes and upright-or-tilted cylinders scattered over a 9 x 7 m floor.
    fn tilted_boxes_and_cylinders(n: usize) -> Vec<Primitive> {
        (0..n)
            .map(|i| {
                let f = i as f32;
                Primitive::new(
                    &RigidTransform::new(
                        glam::Quat::from_rotation_z(f * 0.37)
                            * glam::Quat::from_rotation_x(f * 0.05),
                        Vec3::new((f * 1.7) % 9.0, (f * 2.3) % 7.0, (f * 0.31) % 2.0),
                    ),
                    Vec3::new(0.2 + (f % 3.0) * 0.1, 0.15, 0.3),
                    i % 3 == 0,
                )
            })
            .collect()
    }

    #[test]
    fn tile_candidates_give_the_same_hits_as_the_walk() {
        let prims = tilted_boxes_and_cylinders(120);
        let bvh = Bvh::build(&prims);
        let mut cands = Candidates::default();
        for o in [Vec3A::new(4.0, 3.0, 1.0), Vec3A::new(0.5, 6.2, 0.31)] {
            let view = bvh.seen_from(o);
            // Tiles of a 24-pixel-square image plane at z = 1 in a rotated camera frame.
            for yaw in [0.0f32, 1.3, 2.9, 4.4] {
                let rot = glam::Mat3A::from_rotation_z(yaw) * glam::Mat3A::from_rotation_x(-1.4);
                let dir =
                    |u: f32, v: f32| rot * Vec3A::new((u - 12.0) * 0.06, (v - 12.0) * 0.06, 1.0);
                for (tu, tv) in [(0.0, 0.0), (8.0, 0.0), (16.0, 8.0), (8.0, 16.0)] {
                    let cone = RayCone::new([
                        dir(tu - 0.5, tv - 0.5),
                        dir(tu + 7.5, tv - 0.5),
                        dir(tu + 7.5, tv + 7.5),
                        dir(tu - 0.5, tv + 7.5),
                    ]);
                    view.gather(&cone, &mut cands);
                    assert!(cands.0.len() < prims.len(), "the cone culls something");
                    for k in 0..64 {
                        let d = dir(tu + (k % 8) as f32, tv + (k / 8) as f32);
                        let (x, y) = (view.cast(d, 100.0), view.cast_among(&cands, d, 100.0));
                        assert_eq!(
                            x.map(|(t, i)| (t.to_bits(), i)),
                            y.map(|(t, i)| (t.to_bits(), i)),
                            "yaw {yaw} tile {tu},{tv} ray {k}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_origin_view_gives_the_same_hits_bit_for_bit() {
        let prims = tilted_boxes_and_cylinders(80);
        let bvh = Bvh::build(&prims);
        for o in [Vec3A::new(4.0, 3.0, 1.0), Vec3A::new(0.5, 6.2, 0.31)] {
            let view = bvh.seen_from(o);
            for k in 0..2000 {
                let a = k as f32 * 0.0031 * std::f32::consts::TAU;
                let d = Vec3A::new(a.cos(), a.sin(), ((k % 11) as f32 - 5.0) * 0.07);
                let (x, y) = (bvh.cast(o, d, 100.0), view.cast(d, 100.0));
                assert_eq!(
                    x.map(|(t, i)| (t.to_bits(), i)),
                    y.map(|(t, i)| (t.to_bits(), i)),
                    "ray {k}"
                );
            }
        }
    }
}
