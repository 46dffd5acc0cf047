//! Fusion of per-frame detections into persistent objects: class-gated association on
//! 3D IoU or centre distance (a different class only at a large IoU: a label flip of the
//! same object, whose class is then the one with the most score), confidence accumulated
//! as a noisy-or of detection scores, score-weighted box averaging, and removal of
//! objects that were never confirmed and have not been seen for a while.
//!
//! With a view model ([`ObjectFusion::update_in_view`]: would this box have been seen in
//! this frame?) fusion also counts misses, and removes any object, confirmed or not, that
//! the camera saw well without detecting it too often for its detections: a detector
//! that fires on the same wrong spot twice confirms a false positive, and over hundreds
//! of frames a room filled with them (200 objects in one living room).

use garvey_core::ecs::{ObjectId, RgbdFrame};
use garvey_core::frames::RigidTransform;
use garvey_core::geometry::OrientedBox;
use garvey_core::taxonomy::ObjectClassId;
use serde::{Deserialize, Serialize};
use std::f32::consts::PI;

/// Association and confirmation rules.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FusionConfig {
    /// A detection matches an object of its class at this 3D IoU or more...
    pub min_iou: f32,
    /// ...or when the centres are at most this far apart, metres.
    pub max_center_distance_m: f32,
    /// Observations needed to confirm an object.
    pub confirm_observations: u32,
    /// Confidence needed to confirm an object.
    pub confirm_confidence: f32,
    /// Unconfirmed objects not seen for this long are removed, seconds.
    pub stale_after_s: f64,
    /// Weight of a new observation's box against the running average, 0..1 (at most;
    /// early observations weigh more, so the box settles quickly).
    pub max_box_update: f32,
    /// Detections scoring less are not fused at all: the proposal threshold is set low
    /// for recall (a proposal missed is a 3D box lost), and the 3D boxes the detector is
    /// unsure of are mostly false positives that, fused over hundreds of frames, fill a
    /// room with furniture it does not have (the SOOR classifier uses the same 0.3).
    pub min_score: f32,
    /// A detection of another class goes into an object at this 3D IoU or more (the same
    /// thing labelled differently); else it makes an object of its own.
    pub cross_class_iou: f32,
    /// With a view model: an object expected in view this many times or more...
    pub min_expected_views: u32,
    /// ...is removed when detected in less than this share of those views (the 2D
    /// detector finds about half of the furniture it sees; a false positive comes back
    /// far less often).
    pub min_hit_ratio: f32,
    /// Two boxes of one class are one thing when they overlap at this 3D IoU or more...
    pub duplicate_iou: f32,
    /// ...or when their centres are closer than this share of the smaller box's shorter
    /// footprint side (two real chairs side by side are a chair's width apart). A
    /// frame's duplicate detections go into one object, and objects that have drifted
    /// into one another merge: with one-to-one matching, two proposals of one chair in
    /// every frame kept two chairs, and ONNX missions ended with 3 fused objects for
    /// every true one in view.
    pub duplicate_side_fraction: f32,
    /// Objects of different classes stand in one place, and are one thing labelled two
    /// ways, when one's centre lies in the inner share of the other's footprint (this
    /// fraction of its half extents; 0, the default, turns the rule off; 0.75 was
    /// measured: it halved the false objects of ONNX missions, but offices' search found
    /// the phone in 5 of 10 development seeds against 7 without it)...
    pub one_place_footprint_fraction: f32,
    /// ...and their heights overlap at least this much (intersection over union of the
    /// two height intervals), so books on a table or a phone on it stay apart. The 2D
    /// detector calls one coffee table a table, a chair and a desk in turn, and each
    /// label's box keeps its class's size, so the cross-class IoU rule missed them: 96 of
    /// 127 false objects in two 120 s ONNX missions lay on a real object of another class.
    pub one_place_height_iou: f32,
}

impl Default for FusionConfig {
    fn default() -> Self {
        Self {
            min_iou: 0.1,
            max_center_distance_m: 0.5,
            confirm_observations: 2,
            confirm_confidence: 0.6,
            stale_after_s: 5.0,
            max_box_update: 0.5,
            min_score: 0.3,
            cross_class_iou: 0.45,
            min_expected_views: 4,
            min_hit_ratio: 0.25,
            duplicate_iou: 0.4,
            duplicate_side_fraction: 0.5,
            one_place_footprint_fraction: 0.0,
            one_place_height_iou: 0.5,
        }
    }
}

/// Whether two boxes of one class are the same thing ([`FusionConfig::duplicate_iou`],
/// [`FusionConfig::duplicate_side_fraction`]).
pub fn same_thing(a: &OrientedBox, b: &OrientedBox, config: &FusionConfig) -> bool {
    let side = |o: &OrientedBox| 2.0 * o.half_extents.x.min(o.half_extents.y);
    let near = config.duplicate_side_fraction * side(a).min(side(b));
    let d = a.center_distance(b);
    // Boxes farther apart than their half-diagonals together cannot overlap: no IoU.
    let apart = d > a.half_extents.length() + b.half_extents.length();
    d < near || (!apart && a.iou(b) >= config.duplicate_iou)
}

/// Whether two boxes of different classes stand in one place
/// ([`FusionConfig::one_place_footprint_fraction`], [`FusionConfig::one_place_height_iou`]).
pub fn one_place(a: &OrientedBox, b: &OrientedBox, config: &FusionConfig) -> bool {
    let f = config.one_place_footprint_fraction;
    let inside = |outer: &OrientedBox, p: glam::Vec3| {
        let d = (p - outer.center).truncate();
        let (ax, ay) = outer.axes_2d();
        d.dot(ax).abs() <= f * outer.half_extents.x && d.dot(ay).abs() <= f * outer.half_extents.y
    };
    f > 0.0
        && (inside(a, b.center) || inside(b, a.center))
        && height_iou(a, b) >= config.one_place_height_iou
}

/// Intersection over union of two boxes' height intervals.
fn height_iou(a: &OrientedBox, b: &OrientedBox) -> f32 {
    let (a0, a1) = (a.center.z - a.half_extents.z, a.center.z + a.half_extents.z);
    let (b0, b1) = (b.center.z - b.half_extents.z, b.center.z + b.half_extents.z);
    let inter = (a1.min(b1) - a0.max(b0)).max(0.0);
    let union = a1.max(b1) - a0.min(b0);
    if union > 0.0 { inter / union } else { 0.0 }
}

/// For each detection, the better-scoring one of its class it duplicates (None: it stands
/// on its own, or is not `usable`, which neither keeps nor duplicates anything). Best
/// first, so a chain of overlaps keeps its best box.
pub fn duplicate_detections(
    detections: &[FusionInput],
    config: &FusionConfig,
    usable: impl Fn(&FusionInput) -> bool,
) -> Vec<Option<usize>> {
    let mut order: Vec<usize> = (0..detections.len()).collect();
    order.sort_by(|&a, &b| {
        detections[b]
            .score
            .total_cmp(&detections[a].score)
            .then(a.cmp(&b))
    });
    let mut of = vec![None; detections.len()];
    let mut kept: Vec<usize> = Vec::new();
    for i in order {
        let d = &detections[i];
        if !usable(d) {
            continue;
        }
        of[i] = kept.iter().copied().find(|&k| {
            detections[k].class == d.class && same_thing(&detections[k].bbox, &d.bbox, config)
        });
        if of[i].is_none() {
            kept.push(i);
        }
    }
    of
}

/// One detection as fusion sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FusionInput {
    /// Class.
    pub class: ObjectClassId,
    /// Score, 0..1.
    pub score: f32,
    /// Box in the map.
    pub bbox: OrientedBox,
}

/// A fused object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackedObject {
    /// Stable id.
    pub id: ObjectId,
    /// Class.
    pub class: ObjectClassId,
    /// Fused box, map frame.
    pub bbox: OrientedBox,
    /// Noisy-or of the detection scores, 0..1.
    pub confidence: f32,
    /// Frames that saw it.
    pub observations: u32,
    /// First and last observation, mission seconds.
    pub first_seen_s: f64,
    /// Last observation, mission seconds.
    pub last_seen_s: f64,
    /// Confirmed objects are never removed as stale.
    pub confirmed: bool,
    /// Frames in which the view model expected it and it was not detected.
    pub misses: u32,
    /// Summed detection score per class; `class` is the one with the most.
    pub class_votes: Vec<(ObjectClassId, f32)>,
}

impl TrackedObject {
    /// Share of the frames it was expected in (or detected in) that detected it.
    pub fn hit_ratio(&self) -> f32 {
        self.observations as f32 / (self.observations + self.misses).max(1) as f32
    }

    fn vote(&mut self, class: ObjectClassId, score: f32) {
        match self.class_votes.iter_mut().find(|(c, _)| *c == class) {
            Some((_, v)) => *v += score,
            None => self.class_votes.push((class, score)),
        }
        if let Some((c, _)) = self
            .class_votes
            .iter()
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
        {
            self.class = *c;
        }
    }
}

/// What one update changed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FusionUpdate {
    /// Objects created this frame.
    pub created: Vec<ObjectId>,
    /// Objects matched and updated this frame.
    pub updated: Vec<ObjectId>,
    /// Objects removed as stale.
    pub removed: Vec<ObjectId>,
    /// For each input detection, the object it went into.
    pub assignment: Vec<ObjectId>,
}

/// The set of fused objects.
#[derive(Debug, Clone, Default)]
pub struct ObjectFusion {
    /// Rules.
    pub config: FusionConfig,
    objects: Vec<TrackedObject>,
    next_id: u32,
}

/// The yaw equivalent to `yaw` (modulo pi, since a box turned by half a turn is the same
/// box) that is nearest to `reference`.
fn nearest_equivalent_yaw(yaw: f32, reference: f32) -> f32 {
    let d = (yaw - reference + PI / 2.0).rem_euclid(PI) - PI / 2.0;
    reference + d
}

impl ObjectFusion {
    /// Empty, with these rules.
    pub fn new(config: FusionConfig) -> Self {
        Self {
            config,
            objects: Vec::new(),
            next_id: 0,
        }
    }

    /// The objects, in creation order.
    pub fn objects(&self) -> &[TrackedObject] {
        &self.objects
    }

    /// The object with this id.
    pub fn get(&self, id: ObjectId) -> Option<&TrackedObject> {
        self.objects.iter().find(|o| o.id == id)
    }

    fn gate(&self, o: &TrackedObject, d: &FusionInput) -> Option<f32> {
        let iou = o.bbox.iou(&d.bbox);
        if o.class != d.class {
            // Another label for the same thing, ranked below every same-class match.
            return (iou >= self.config.cross_class_iou).then_some(iou - 2.0);
        }
        let dist = o.bbox.center_distance(&d.bbox);
        // Big objects get a proportionally wider gate: half their footprint diagonal.
        let reach = self
            .config
            .max_center_distance_m
            .max(0.5 * o.bbox.half_extents.truncate().length());
        if iou >= self.config.min_iou || dist <= reach {
            // Higher is better: IoU first, then closeness.
            Some(iou + 1.0 / (1.0 + dist))
        } else {
            None
        }
    }

    /// Fuses one frame's detections at `stamp_s`, then removes stale unconfirmed objects.
    /// Without a view model no miss is counted.
    pub fn update(&mut self, stamp_s: f64, detections: &[FusionInput]) -> FusionUpdate {
        self.update_in_view(stamp_s, detections, |_, _| false)
    }

    /// [`update`](Self::update), with `in_view` saying whether the frame should have shown
    /// an object of this class with this box (in the image, near enough, not hidden, and
    /// a class the detector looked for in this frame): an object it
    /// shows but no detection matched counts a miss, and objects detected in too few of
    /// the frames that should have shown them are removed.
    pub fn update_in_view(
        &mut self,
        stamp_s: f64,
        detections: &[FusionInput],
        in_view: impl Fn(ObjectClassId, &OrientedBox) -> bool,
    ) -> FusionUpdate {
        let mut result = FusionUpdate {
            assignment: vec![ObjectId(u32::MAX); detections.len()],
            ..Default::default()
        };
        // Candidate pairs, best first; greedy one-to-one matching.
        let mut pairs: Vec<(f32, usize, usize)> = Vec::new();
        let valid = |d: &FusionInput| {
            d.bbox.is_valid() && d.score.is_finite() && d.score >= self.config.min_score
        };
        // A duplicate goes where the detection it duplicates goes.
        let duplicate_of = duplicate_detections(detections, &self.config, valid);
        let usable = |di: usize, d: &FusionInput| valid(d) && duplicate_of[di].is_none();
        for (di, d) in detections.iter().enumerate() {
            if !usable(di, d) {
                continue;
            }
            for (oi, o) in self.objects.iter().enumerate() {
                if let Some(s) = self.gate(o, d) {
                    pairs.push((s, di, oi));
                }
            }
        }
        pairs.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let mut det_used = vec![false; detections.len()];
        let mut obj_used = vec![false; self.objects.len()];
        for (_, di, oi) in pairs {
            if det_used[di] || obj_used[oi] {
                continue;
            }
            det_used[di] = true;
            obj_used[oi] = true;
            let d = &detections[di];
            let cfg = self.config;
            let o = &mut self.objects[oi];
            let w = (d.score / (o.observations as f32 + d.score)).min(cfg.max_box_update);
            let yaw = nearest_equivalent_yaw(d.bbox.yaw, o.bbox.yaw);
            // A box turned by 90° with swapped extents is the same box: compare both.
            let (he, yaw) = {
                let swapped = glam::Vec3::new(
                    d.bbox.half_extents.y,
                    d.bbox.half_extents.x,
                    d.bbox.half_extents.z,
                );
                let alt = nearest_equivalent_yaw(d.bbox.yaw + PI / 2.0, o.bbox.yaw);
                if (alt - o.bbox.yaw).abs() < (yaw - o.bbox.yaw).abs() {
                    (swapped, alt)
                } else {
                    (d.bbox.half_extents, yaw)
                }
            };
            o.bbox.center = o.bbox.center.lerp(d.bbox.center, w);
            o.bbox.half_extents = o.bbox.half_extents.lerp(he, w);
            o.bbox.yaw += (yaw - o.bbox.yaw) * w;
            o.confidence = 1.0 - (1.0 - o.confidence) * (1.0 - d.score.clamp(0.0, 1.0));
            o.vote(d.class, d.score.clamp(0.0, 1.0));
            o.observations += 1;
            o.last_seen_s = stamp_s;
            o.confirmed |= o.observations >= cfg.confirm_observations
                && o.confidence >= cfg.confirm_confidence;
            result.updated.push(o.id);
            result.assignment[di] = o.id;
        }
        for (di, d) in detections.iter().enumerate() {
            if det_used[di] || !usable(di, d) {
                continue;
            }
            let id = ObjectId(self.next_id);
            self.next_id += 1;
            let confidence = d.score.clamp(0.0, 1.0);
            self.objects.push(TrackedObject {
                id,
                class: d.class,
                bbox: d.bbox,
                confidence,
                observations: 1,
                first_seen_s: stamp_s,
                last_seen_s: stamp_s,
                confirmed: 1 >= self.config.confirm_observations
                    && confidence >= self.config.confirm_confidence,
                misses: 0,
                class_votes: vec![(d.class, confidence)],
            });
            result.created.push(id);
            result.assignment[di] = id;
        }
        for (di, of) in duplicate_of.iter().enumerate() {
            if let Some(k) = of {
                result.assignment[di] = result.assignment[*k];
            }
        }
        for (o, used) in self.objects.iter_mut().zip(&obj_used) {
            if !used && in_view(o.class, &o.bbox) {
                o.misses += 1;
            }
        }
        self.merge_duplicates(&mut result);
        let stale = self.config.stale_after_s;
        let cfg = self.config;
        self.objects.retain(|o| {
            let unlikely = o.observations + o.misses >= cfg.min_expected_views
                && o.hit_ratio() < cfg.min_hit_ratio;
            let keep = !unlikely && (o.confirmed || stamp_s - o.last_seen_s <= stale);
            if !keep {
                result.removed.push(o.id);
            }
            keep
        });
        result
    }
}

impl ObjectFusion {
    /// Merges objects that have come to be the same thing (of one class, [`same_thing`];
    /// of two, [`one_place`]) into the one seen more often; the other is listed as removed
    /// (and its detections as going into the one kept). The class is the one with the
    /// most summed score, and its box keeps the size of that class's box.
    fn merge_duplicates(&mut self, result: &mut FusionUpdate) {
        let cfg = self.config;
        let mut i = 0;
        while i < self.objects.len() {
            let dup = (i + 1..self.objects.len()).find(|&j| {
                let (a, b) = (&self.objects[i], &self.objects[j]);
                match a.class == b.class {
                    true => same_thing(&a.bbox, &b.bbox, &cfg),
                    false => one_place(&a.bbox, &b.bbox, &cfg),
                }
            });
            let Some(j) = dup else {
                i += 1;
                continue;
            };
            let (keep, gone) = if self.objects[j].observations > self.objects[i].observations {
                (j, i)
            } else {
                (i, j)
            };
            let g = self.objects[gone].clone();
            let k = &mut self.objects[keep];
            let w = g.observations as f32 / (k.observations + g.observations).max(1) as f32;
            k.bbox.center = k.bbox.center.lerp(g.bbox.center, w);
            k.confidence = 1.0 - (1.0 - k.confidence) * (1.0 - g.confidence);
            let kept_class = k.class;
            for (c, v) in &g.class_votes {
                k.vote(*c, *v);
            }
            if k.class != kept_class && k.class == g.class {
                k.bbox.half_extents = g.bbox.half_extents;
                k.bbox.yaw = g.bbox.yaw;
            }
            k.observations += g.observations;
            k.misses += g.misses;
            k.first_seen_s = k.first_seen_s.min(g.first_seen_s);
            k.last_seen_s = k.last_seen_s.max(g.last_seen_s);
            k.confirmed |= g.confirmed;
            let kept_id = k.id;
            for a in result.assignment.iter_mut().filter(|a| **a == g.id) {
                *a = kept_id;
            }
            result.created.retain(|id| *id != g.id);
            result.updated.retain(|id| *id != g.id);
            if !result.updated.contains(&kept_id) && !result.created.contains(&kept_id) {
                result.updated.push(kept_id);
            }
            result.removed.push(g.id);
            self.objects.remove(gone);
            // Look at the same slot again: what is there now may merge too.
        }
    }
}

/// Whether a frame should have shown an object: the view model behind fusion's misses.
/// Conservative, so only clear misses count: the box's centre projects well inside the
/// image, between `min_depth_m` and `max_depth_m` ahead, at least `min_size_px` across,
/// and the depth image there is not nearer than the box's front (nothing hides it; an
/// invalid depth pixel says nothing, so it is not expected).
#[derive(Debug, Clone, Copy)]
pub struct FrameView<'a> {
    frame: &'a RgbdFrame,
    optical_from_map: RigidTransform,
    /// Nearest and farthest centre depth, metres.
    pub min_depth_m: f32,
    /// See `min_depth_m`.
    pub max_depth_m: f32,
    /// Smallest apparent size (footprint diagonal), pixels.
    pub min_size_px: f32,
    /// Margin kept from the image border, as a fraction of its width and height.
    pub margin: f32,
}

impl<'a> FrameView<'a> {
    /// The view of `frame`, with defaults that suit the committed 2D detector: its input
    /// is 320 pixels wide, so the smallest size is 24 px of that width (48 px of a
    /// 640-pixel frame, which the detector sees halved).
    pub fn new(frame: &'a RgbdFrame) -> Self {
        Self {
            frame,
            optical_from_map: frame.frames.map_from_optical().inverse(),
            min_depth_m: 0.5,
            max_depth_m: 5.0,
            min_size_px: 24.0 * frame.intrinsics.width as f32 / 320.0,
            margin: 0.08,
        }
    }

    /// Whether `b` (map frame) should have been detected in this frame.
    pub fn shows(&self, b: &OrientedBox) -> bool {
        let k = self.frame.intrinsics;
        let c = self.optical_from_map.transform_point(b.center);
        if !(self.min_depth_m..=self.max_depth_m).contains(&c.z) {
            return false;
        }
        let (u, v) = (k.fx * c.x / c.z + k.cx, k.fy * c.y / c.z + k.cy);
        let (w, h) = (k.width as f32, k.height as f32);
        if u < self.margin * w
            || u > (1.0 - self.margin) * w
            || v < self.margin * h
            || v > (1.0 - self.margin) * h
        {
            return false;
        }
        let radius = b.half_extents.truncate().length();
        if 2.0 * radius * k.fx / c.z < self.min_size_px {
            return false;
        }
        let i = v as usize * k.width as usize + u as usize;
        match self.frame.depth_m.get(i) {
            Some(d) if d.is_finite() => *d >= c.z - radius - 0.3,
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn det(class: u16, x: f32, score: f32) -> FusionInput {
        FusionInput {
            class: ObjectClassId(class),
            score,
            bbox: OrientedBox::new(Vec3::new(x, 0.0, 0.4), Vec3::new(1.0, 0.6, 0.8), 0.0),
        }
    }

    #[test]
    fn repeated_detections_fuse_into_one_confirmed_object() {
        let mut f = ObjectFusion::new(FusionConfig::default());
        let u = f.update(0.0, &[det(1, 2.0, 0.5)]);
        assert_eq!(u.created.len(), 1);
        assert!(!f.objects()[0].confirmed);
        let u = f.update(0.2, &[det(1, 2.1, 0.5)]);
        assert_eq!(u.created.len(), 0);
        assert_eq!(u.updated, vec![ObjectId(0)]);
        let o = &f.objects()[0];
        assert_eq!(o.observations, 2);
        assert!((o.confidence - 0.75).abs() < 1e-6);
        assert!(o.confirmed);
        assert!(o.bbox.center.x > 2.0 && o.bbox.center.x < 2.1);
        // Confirmed objects survive long absences.
        f.update(100.0, &[]);
        assert_eq!(f.objects().len(), 1);
    }

    #[test]
    fn classes_gate_the_association_and_unconfirmed_objects_go_stale() {
        let mut f = ObjectFusion::new(FusionConfig::default());
        f.update(0.0, &[det(1, 2.0, 0.9), det(2, 2.0, 0.3)]);
        assert_eq!(f.objects().len(), 2);
        f.update(1.0, &[det(1, 2.0, 0.9)]);
        let u = f.update(10.0, &[]);
        assert_eq!(u.removed, vec![ObjectId(1)]);
        assert_eq!(f.objects().len(), 1);
        assert_eq!(f.objects()[0].class, ObjectClassId(1));
    }

    #[test]
    fn far_detections_make_new_objects_and_matching_is_one_to_one() {
        let mut f = ObjectFusion::new(FusionConfig::default());
        f.update(0.0, &[det(3, 0.0, 0.9), det(3, 5.0, 0.9)]);
        // Two detections within the first object's gate, of two things (0.45 m apart,
        // IoU 0.38): only one may take it.
        let u = f.update(0.1, &[det(3, 0.05, 0.9), det(3, 0.5, 0.9)]);
        assert_eq!(u.updated.len(), 1);
        assert_eq!(u.created.len(), 1);
        assert_eq!(u.assignment[0], ObjectId(0));
        assert_eq!(f.objects().len(), 3);
    }

    #[test]
    fn duplicate_detections_of_one_thing_make_one_object_and_drifted_objects_merge() {
        let mut f = ObjectFusion::new(FusionConfig::default());
        // Two boxes of one chair in every frame, a few cm apart.
        for k in 0..5 {
            let u = f.update(k as f64 * 0.2, &[det(3, 0.0, 0.9), det(3, 0.06, 0.7)]);
            assert_eq!(u.assignment[0], u.assignment[1], "frame {k}");
        }
        assert_eq!(f.objects().len(), 1, "{:?}", f.objects());
        assert_eq!(f.objects()[0].observations, 5);
        // Duplicates made while the rule was off (as one-to-one matching alone made them):
        // with it on they merge into the one seen more often, the other listed as removed.
        let off = FusionConfig {
            duplicate_iou: 2.0,
            duplicate_side_fraction: 0.0,
            ..FusionConfig::default()
        };
        let mut f = ObjectFusion::new(off);
        f.update(0.0, &[det(3, 0.0, 0.9)]);
        for k in 1..4 {
            f.update(k as f64 * 0.2, &[det(3, 0.0, 0.9), det(3, 0.08, 0.8)]);
        }
        assert_eq!(f.objects().len(), 2);
        f.config = FusionConfig::default();
        let u = f.update(1.0, &[]);
        assert_eq!(f.objects().len(), 1, "{:?}", f.objects());
        assert_eq!(
            (f.objects()[0].id, f.objects()[0].observations),
            (ObjectId(0), 7)
        );
        assert_eq!(u.removed, vec![ObjectId(1)]);
        assert_eq!(u.updated, vec![ObjectId(0)]);
        // Different classes never merge while the one-place rule is off (the default).
        let mut f = ObjectFusion::new(FusionConfig::default());
        f.update(0.0, &[det(3, 0.0, 0.9), det(4, 0.0, 0.9)]);
        assert_eq!(f.objects().len(), 2);
    }

    #[test]
    fn one_thing_labelled_two_ways_merges_and_things_on_it_stay_apart() {
        let table = |class: u16, x: f32, score: f32| det(class, x, score);
        let on = FusionConfig {
            one_place_footprint_fraction: 0.75,
            ..FusionConfig::default()
        };
        let mut f = ObjectFusion::new(on);
        // A table the detector also calls a chair, with the chair's smaller box 10 cm off
        // its centre: one object, of the class with more score, with that class's box.
        let mut chair = table(4, 0.1, 0.4);
        chair.bbox.half_extents = Vec3::new(0.25, 0.25, 0.4);
        for k in 0..3 {
            f.update(k as f64 * 0.2, &[table(3, 0.0, 0.9), chair]);
        }
        assert_eq!(f.objects().len(), 1, "{:?}", f.objects());
        let o = &f.objects()[0];
        assert_eq!((o.class, o.observations), (ObjectClassId(3), 6));
        assert!(
            (o.bbox.half_extents - Vec3::new(0.5, 0.3, 0.4)).length() < 1e-4,
            "{o:?}"
        );
        // Books on the table (above it) and a chair beside it (centre outside the inner
        // three quarters of the table's footprint) stay apart.
        let mut books = table(5, 0.0, 0.9);
        books.bbox = OrientedBox::new(Vec3::new(0.0, 0.0, 0.9), Vec3::new(0.3, 0.2, 0.2), 0.0);
        let mut beside = chair;
        beside.bbox.center.x = 0.45;
        beside.score = 0.9;
        let mut f = ObjectFusion::new(on);
        f.update(0.0, &[table(3, 0.0, 0.9), books, beside]);
        assert_eq!(f.objects().len(), 3, "{:?}", f.objects());
        // The rule off (the default): the table and the chair on it stay two objects.
        let mut f = ObjectFusion::new(FusionConfig::default());
        f.update(0.0, &[table(3, 0.0, 0.9), chair]);
        assert_eq!(f.objects().len(), 2);
    }

    #[test]
    fn half_turned_and_quarter_turned_boxes_average_without_spinning() {
        let mut f = ObjectFusion::new(FusionConfig::default());
        let mut a = det(1, 0.0, 0.9);
        a.bbox.yaw = 0.1;
        f.update(0.0, &[a]);
        let mut b = a;
        b.bbox.yaw = 0.1 + PI; // the same box
        f.update(0.1, &[b]);
        assert!((f.objects()[0].bbox.yaw - 0.1).abs() < 1e-5);
        let mut c = a;
        c.bbox.yaw = 0.1 + PI / 2.0;
        c.bbox.half_extents = Vec3::new(0.3, 0.5, 0.4); // swapped: the same box again
        f.update(0.2, &[c]);
        let o = &f.objects()[0];
        assert!((o.bbox.yaw - 0.1).abs() < 1e-4, "{o:?}");
        assert!((o.bbox.half_extents - Vec3::new(0.5, 0.3, 0.4)).length() < 1e-4);
    }

    #[test]
    fn a_label_flip_joins_the_object_and_the_class_follows_the_votes() {
        let mut f = ObjectFusion::new(FusionConfig::default());
        f.update(0.0, &[det(1, 2.0, 0.6)]);
        // The same box as class 2: one object, still class 1 (0.6 against 0.3)...
        let u = f.update(0.1, &[det(2, 2.0, 0.3)]);
        assert!(u.created.is_empty(), "{u:?}");
        assert_eq!(f.objects().len(), 1);
        assert_eq!(f.objects()[0].class, ObjectClassId(1));
        // ...until class 2 has more score.
        f.update(0.2, &[det(2, 2.0, 0.5)]);
        assert_eq!(f.objects()[0].class, ObjectClassId(2));
        // A box of another class beside it (IoU below the cross-class gate) stays apart.
        let u = f.update(0.3, &[det(3, 2.7, 0.9)]);
        assert_eq!(u.created.len(), 1);
    }

    #[test]
    fn objects_seen_often_but_rarely_detected_are_removed_even_when_confirmed() {
        let mut f = ObjectFusion::new(FusionConfig::default());
        // A false positive detected twice (confirmed), then in view and not detected.
        f.update_in_view(0.0, &[det(1, 2.0, 0.9)], |_, _| true);
        f.update_in_view(0.1, &[det(1, 2.0, 0.9)], |_, _| true);
        assert!(f.objects()[0].confirmed);
        // A real object detected every other frame it is in view.
        let real = |hit: bool| if hit { vec![det(1, 6.0, 0.9)] } else { vec![] };
        let mut removed = Vec::new();
        for k in 0..12 {
            let dets = real(k % 2 == 0);
            let u = f.update_in_view(0.2 + k as f64 * 0.1, &dets, |_, _| true);
            removed.extend(u.removed);
        }
        assert_eq!(removed, vec![ObjectId(0)], "{:?}", f.objects());
        let left: Vec<_> = f.objects().iter().map(|o| o.id).collect();
        assert_eq!(left, vec![ObjectId(1)]);
        assert!((f.objects()[0].hit_ratio() - 0.5).abs() < 0.1);
        // Out of view nothing is missed.
        let before = f.objects()[0].misses;
        f.update_in_view(5.0, &[], |_, _| false);
        assert_eq!(f.objects()[0].misses, before);
    }

    #[test]
    fn objects_of_a_class_the_frame_did_not_look_for_count_no_miss() {
        let mut f = ObjectFusion::new(FusionConfig::default());
        // A target (class 7) and a chair (class 1), both in view of every frame.
        f.update_in_view(0.0, &[det(7, 0.0, 0.9), det(1, 4.0, 0.9)], |_, _| true);
        f.update_in_view(0.2, &[det(7, 0.0, 0.9), det(1, 4.0, 0.9)], |_, _| true);
        // Ten frames the target detector skipped (its rate limit) and the furniture
        // detector missed the chair in.
        let not_looked_for = [ObjectClassId(7)];
        for k in 0..10 {
            let t = 0.3 + k as f64 * 0.07;
            f.update_in_view(t, &[], |class, _| !not_looked_for.contains(&class));
        }
        let target = f.objects().iter().find(|o| o.class == ObjectClassId(7));
        assert_eq!(target.map(|o| o.misses), Some(0), "{:?}", f.objects());
        assert!(
            f.objects().iter().all(|o| o.class != ObjectClassId(1)),
            "the chair was missed in 10 frames"
        );
    }

    #[test]
    fn invalid_boxes_are_ignored() {
        let mut f = ObjectFusion::new(FusionConfig::default());
        let mut d = det(1, 0.0, 0.9);
        d.bbox.center.x = f32::NAN;
        let u = f.update(0.0, &[d]);
        assert!(f.objects().is_empty());
        assert_eq!(u.assignment, vec![ObjectId(u32::MAX)]);
    }
}
