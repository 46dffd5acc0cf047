//! SOOR-3D, the scene encoding of `SOOR.md`, as a pure function from boxes to tokens.
//!
//! A scene is a list of [`SceneObject`]s (class + axis-aligned extent in the encoding
//! frame). Objects are sorted by descending volume (ties: class index, then centre x, y,
//! z), every ordered pair (i, j), i != j, becomes six words
//! `Attribute(i) Object(i) Relation(V) Relation(D) Attribute(j) Object(j)`, pairs run in
//! lexicographic (i, j) order and the first [`MAX_PAIRS`] are kept. One object pairs with
//! itself; no object gives no pairs.
//!
//! Arithmetic is f64 with a fixed evaluation order (sums of squares x, y, z, then sqrt) so
//! the Python training code (`training/soor/soor_encoding.py`) produces the same tokens;
//! the golden files in `tests/golden/` hold both implementations to it.

use serde::{Deserialize, Serialize};

/// Most pairs a scene keeps (1200 words).
pub const MAX_PAIRS: usize = 200;

/// Words per pair in the full encoding.
pub const WORDS_PER_PAIR: usize = 6;

/// One object: class index and axis-aligned extent in the encoding frame, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SceneObject {
    /// Object class index in the taxonomy.
    pub class: u16,
    /// Min corner (x1, y1, z1).
    pub min: [f64; 3],
    /// Max corner (x2, y2, z2).
    pub max: [f64; 3],
}

impl SceneObject {
    /// Box volume, m^3.
    pub fn volume_m3(&self) -> f64 {
        (self.max[0] - self.min[0]) * (self.max[1] - self.min[1]) * (self.max[2] - self.min[2])
    }

    /// Box centre.
    pub fn center(&self) -> [f64; 3] {
        [
            (self.min[0] + self.max[0]) * 0.5,
            (self.min[1] + self.max[1]) * 0.5,
            (self.min[2] + self.max[2]) * 0.5,
        ]
    }

    /// The extent of a gravity-aligned box with centre `c`, half extents `half` (along
    /// its own x, y, z) and heading given by the direction `(dx, dy)` of its own x axis.
    /// Uses the direction's normalised components instead of trigonometry so that every
    /// implementation computes the same bits.
    pub fn from_oriented(class: u16, c: [f64; 3], half: [f64; 3], dir: [f64; 2]) -> Self {
        let norm = (dir[0] * dir[0] + dir[1] * dir[1]).sqrt();
        let (cos, sin) = if norm > 0.0 {
            ((dir[0] / norm).abs(), (dir[1] / norm).abs())
        } else {
            (1.0, 0.0)
        };
        let ex = cos * half[0] + sin * half[1];
        let ey = sin * half[0] + cos * half[1];
        let ez = half[2];
        Self {
            class,
            min: [c[0] - ex, c[1] - ey, c[2] - ez],
            max: [c[0] + ex, c[1] + ey, c[2] + ez],
        }
    }

    /// True when every coordinate is finite and min <= max.
    pub fn is_valid(&self) -> bool {
        (0..3).all(|k| {
            self.min[k].is_finite() && self.max[k].is_finite() && self.min[k] <= self.max[k]
        })
    }
}

/// The three volume boundaries between size classes, m^3, ascending.
///
/// Size class = how many thresholds the volume exceeds (strictly): 0 small, 1 medium,
/// 2 large, 3 huge.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SizeThresholds(pub [f64; 3]);

impl SizeThresholds {
    /// The size class (0..=3) of a volume.
    pub fn class_of(&self, volume_m3: f64) -> u8 {
        self.0.iter().filter(|t| volume_m3 > **t).count() as u8
    }

    /// Thresholds from per-class mean volumes (one value per object class that occurs in
    /// the training data): sort, split into four quarters, and take the midpoint between
    /// the last mean of a quarter and the first of the next. Quarter `k` (1..=3) starts at
    /// index `floor(k * n / 4)`. Needs at least 4 means.
    pub fn from_class_means(means_m3: &[f64]) -> Option<Self> {
        if means_m3.len() < 4 || means_m3.iter().any(|m| !m.is_finite()) {
            return None;
        }
        let mut m = means_m3.to_vec();
        m.sort_by(f64::total_cmp);
        let n = m.len();
        let t = |k: usize| {
            let i = k * n / 4;
            (m[i - 1] + m[i]) * 0.5
        };
        Some(Self([t(1), t(2), t(3)]))
    }
}

/// Distance thresholds of Relation(D), metres: a bit is 1 when the distance exceeds it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DistanceThresholds {
    /// Between box centres.
    pub center_m: f64,
    /// Smallest distance between the boxes (0 when they overlap).
    pub min_m: f64,
    /// Largest distance between any two of their corners.
    pub max_m: f64,
}

/// Everything the encoding needs besides the boxes: the assets stored with a model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EncoderConfig {
    /// Size class boundaries.
    pub size: SizeThresholds,
    /// Relation(D) thresholds.
    pub distance: DistanceThresholds,
    /// Pairs kept per scene.
    pub max_pairs: usize,
}

/// The six words of one ordered pair, as raw values (not vocabulary ids).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct PairWords {
    /// Size class of i, 0..=3.
    pub attr_i: u8,
    /// Class of i.
    pub object_i: u16,
    /// Relation(V), 0..=4095.
    pub v: u16,
    /// Relation(D), 0..=7.
    pub d: u8,
    /// Size class of j.
    pub attr_j: u8,
    /// Class of j.
    pub object_j: u16,
}

impl PairWords {
    /// The words in order, as integers.
    pub fn to_array(&self) -> [u16; 6] {
        [
            u16::from(self.attr_i),
            self.object_i,
            self.v,
            u16::from(self.d),
            u16::from(self.attr_j),
            self.object_j,
        ]
    }
}

#[inline]
fn g(x: f64) -> u16 {
    u16::from(x > 0.0)
}

/// Relation(V) of (i, j): Va then Vb, most significant bit first.
pub fn relation_v(i: &SceneObject, j: &SceneObject) -> u16 {
    let (a1, a2, b1, b2) = (&i.min, &i.max, &j.min, &j.max);
    let bits = [
        g(a1[0] - b1[0]),
        g(a1[1] - b1[1]),
        g(a1[2] - b1[2]),
        g(a2[0] - b2[0]),
        g(a2[1] - b2[1]),
        g(a2[2] - b2[2]),
        g(a1[0] - b2[0]),
        g(a1[1] - b2[1]),
        g(a1[2] - b2[2]),
        g(a2[0] - b1[0]),
        g(a2[1] - b1[1]),
        g(a2[2] - b1[2]),
    ];
    bits.iter().fold(0u16, |acc, b| (acc << 1) | b)
}

#[inline]
fn norm3(d: [f64; 3]) -> f64 {
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// The three distances of (i, j): centres, smallest, largest corner to corner.
pub fn distances(i: &SceneObject, j: &SceneObject) -> [f64; 3] {
    let (ci, cj) = (i.center(), j.center());
    let center = norm3([ci[0] - cj[0], ci[1] - cj[1], ci[2] - cj[2]]);
    let gap = |k: usize| (j.min[k] - i.max[k]).max(i.min[k] - j.max[k]).max(0.0);
    let min = norm3([gap(0), gap(1), gap(2)]);
    let far = |k: usize| (i.max[k] - j.min[k]).abs().max((j.max[k] - i.min[k]).abs());
    let max = norm3([far(0), far(1), far(2)]);
    [center, min, max]
}

/// Relation(D) of (i, j): `[d_center > t_c, d_min > t_min, d_max > t_max]`, MSB first.
pub fn relation_d(i: &SceneObject, j: &SceneObject, t: &DistanceThresholds) -> u8 {
    let [c, mn, mx] = distances(i, j);
    (u8::from(c > t.center_m) << 2) | (u8::from(mn > t.min_m) << 1) | u8::from(mx > t.max_m)
}

/// Object indices in encoding order: descending volume, then class, then centre x, y, z.
pub fn object_order(objects: &[SceneObject]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..objects.len()).collect();
    let keys: Vec<(f64, u16, [f64; 3])> = objects
        .iter()
        .map(|o| (o.volume_m3(), o.class, o.center()))
        .collect();
    // IEEE comparison (-0 == 0), like Python's; the sort is stable, so fully equal keys
    // keep input order in both implementations.
    let cmp = |a: f64, b: f64| a.partial_cmp(&b).unwrap_or(std::cmp::Ordering::Equal);
    idx.sort_by(|&a, &b| {
        let (ka, kb) = (&keys[a], &keys[b]);
        cmp(kb.0, ka.0)
            .then(ka.1.cmp(&kb.1))
            .then(cmp(ka.2[0], kb.2[0]))
            .then(cmp(ka.2[1], kb.2[1]))
            .then(cmp(ka.2[2], kb.2[2]))
    });
    idx
}

/// The ordered pairs (indices into `objects`) a scene encodes, in order, truncated.
pub fn pair_order(objects: &[SceneObject], max_pairs: usize) -> Vec<(usize, usize)> {
    let order = object_order(objects);
    if order.len() == 1 {
        return vec![(order[0], order[0])];
    }
    let mut pairs = Vec::with_capacity(max_pairs.min(order.len() * order.len()));
    'outer: for &i in &order {
        for &j in &order {
            if i == j {
                continue;
            }
            if pairs.len() == max_pairs {
                break 'outer;
            }
            pairs.push((i, j));
        }
    }
    pairs
}

/// The words of one ordered pair.
pub fn encode_pair(i: &SceneObject, j: &SceneObject, config: &EncoderConfig) -> PairWords {
    PairWords {
        attr_i: config.size.class_of(i.volume_m3()),
        object_i: i.class,
        v: relation_v(i, j),
        d: relation_d(i, j, &config.distance),
        attr_j: config.size.class_of(j.volume_m3()),
        object_j: j.class,
    }
}

/// Encodes a scene into `out` (cleared first): the pair sequence of `SOOR.md`.
pub fn encode_scene_into(
    objects: &[SceneObject],
    config: &EncoderConfig,
    out: &mut Vec<PairWords>,
) {
    out.clear();
    if objects.is_empty() {
        return;
    }
    for (i, j) in pair_order(objects, config.max_pairs) {
        out.push(encode_pair(&objects[i], &objects[j], config));
    }
}

/// Encodes a scene: the pair sequence of `SOOR.md` (empty for no objects).
pub fn encode_scene(objects: &[SceneObject], config: &EncoderConfig) -> Vec<PairWords> {
    let mut out = Vec::new();
    encode_scene_into(objects, config, &mut out);
    out
}

/// Which words of a pair go to the classifier.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Restriction {
    /// All six words (SOOR-3D).
    Full,
    /// `Object(i) Object(j)` only: the co-occurrence model.
    CoOccurrence,
}

impl Restriction {
    /// Words per pair kept.
    pub fn width(self) -> usize {
        match self {
            Self::Full => WORDS_PER_PAIR,
            Self::CoOccurrence => 2,
        }
    }
}

/// How tokens are laid out for the GRU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    /// One GRU step per word (thesis-faithful), input `[B, T * width]`.
    Words,
    /// One GRU step per pair, input `[B, T, width]`; the step input concatenates the
    /// word embeddings.
    Pairs,
}

/// The shared vocabulary: every word position has its own id range; id 0 is padding.
///
/// Ranges, in order: attr_i (4), object_i (`num_objects`), V (4096), D (8), attr_j (4),
/// object_j (`num_objects`). The co-occurrence restriction uses the object ranges of the
/// same vocabulary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Vocabulary {
    /// Number of object classes.
    pub num_objects: u16,
}

impl Vocabulary {
    /// The padding id.
    pub const PAD: i64 = 0;

    /// First id of each of the six word positions.
    pub fn offsets(&self) -> [i64; 6] {
        let n = i64::from(self.num_objects);
        let a_i = 1;
        let o_i = a_i + 4;
        let v = o_i + n;
        let d = v + 4096;
        let a_j = d + 8;
        let o_j = a_j + 4;
        [a_i, o_i, v, d, a_j, o_j]
    }

    /// Vocabulary size including padding.
    pub fn size(&self) -> i64 {
        self.offsets()[5] + i64::from(self.num_objects)
    }

    /// The ids of one pair's words under a restriction, appended to `out`.
    #[inline]
    pub fn push_ids(&self, pair: &PairWords, restriction: Restriction, out: &mut Vec<i64>) {
        let off = self.offsets();
        let w = pair.to_array();
        match restriction {
            Restriction::Full => {
                for k in 0..6 {
                    out.push(off[k] + i64::from(w[k]));
                }
            }
            Restriction::CoOccurrence => {
                out.push(off[1] + i64::from(w[1]));
                out.push(off[5] + i64::from(w[5]));
            }
        }
    }

    /// The flat token ids of a pair sequence (row-major `[T, width]`; the `words` and
    /// `pairs` layouts hold the same ids, only the tensor shape differs).
    pub fn ids(&self, pairs: &[PairWords], restriction: Restriction) -> Vec<i64> {
        let mut out = Vec::with_capacity(pairs.len() * restriction.width());
        for p in pairs {
            self.push_ids(p, restriction, &mut out);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obj(class: u16, min: [f64; 3], max: [f64; 3]) -> SceneObject {
        SceneObject { class, min, max }
    }

    fn config() -> EncoderConfig {
        EncoderConfig {
            size: SizeThresholds([0.05, 0.3, 1.0]),
            distance: DistanceThresholds {
                center_m: 1.5,
                min_m: 0.5,
                max_m: 3.0,
            },
            max_pairs: MAX_PAIRS,
        }
    }

    #[test]
    fn v_bits_follow_the_spec_order() {
        // i entirely right of, in front of and above j: every difference is positive.
        let j = obj(0, [0.0; 3], [1.0; 3]);
        let i = obj(1, [2.0; 3], [3.0; 3]);
        assert_eq!(relation_v(&i, &j), 0b1111_1111_1111);
        assert_eq!(relation_v(&j, &i), 0);
        // Only x1i > x1j: the most significant bit.
        let i = obj(1, [0.5, 0.0, 0.0], [1.0, 1.0, 1.0]);
        assert_eq!(relation_v(&i, &j) >> 11, 1);
        // Identical boxes: Va all 0; Vb has x2i > x1j etc. (the last three bits).
        assert_eq!(relation_v(&j, &j), 0b000_000_000_111);
    }

    #[test]
    fn thesis_example_shape() {
        // The thesis's `000000000110`: only x2(chair) > x1(table) and y2(chair) > y1(table),
        // i.e. the chair's max corner reaches into the table's min corner in x and y, and
        // the chair stays below the table top.
        let table = obj(8, [0.0, 0.0, 0.5], [1.2, 0.8, 0.75]);
        let chair = obj(3, [-0.4, -0.4, 0.0], [0.1, 0.1, 0.45]);
        assert_eq!(
            format!("{:012b}", relation_v(&chair, &table)),
            "000000000110"
        );
    }

    #[test]
    fn distances_and_d_bits() {
        let a = obj(0, [0.0; 3], [1.0; 3]);
        let b = obj(0, [3.0, 0.0, 0.0], [4.0, 1.0, 1.0]);
        let [c, mn, mx] = distances(&a, &b);
        assert_eq!((c, mn), (3.0, 2.0));
        assert!((mx - (16.0f64 + 1.0 + 1.0).sqrt()).abs() < 1e-12);
        assert_eq!(relation_d(&a, &b, &config().distance), 0b111);
        let overlapping = obj(0, [0.5; 3], [1.5; 3]);
        assert_eq!(distances(&a, &overlapping)[1], 0.0);
        assert_eq!(relation_d(&a, &overlapping, &config().distance), 0b000);
    }

    #[test]
    fn size_classes_and_thresholds_from_means() {
        let t = SizeThresholds([0.05, 0.3, 1.0]);
        assert_eq!(
            [0.01, 0.05, 0.06, 0.3, 0.31, 1.0, 2.0].map(|v| t.class_of(v)),
            [0, 0, 1, 1, 2, 2, 3]
        );
        let means = [8.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];
        assert_eq!(
            SizeThresholds::from_class_means(&means).unwrap().0,
            [2.5, 4.5, 6.5]
        );
        assert!(SizeThresholds::from_class_means(&[1.0, 2.0]).is_none());
    }

    #[test]
    fn order_is_by_volume_then_class_then_centre() {
        let big = obj(5, [0.0; 3], [2.0; 3]);
        let small_b = obj(2, [1.0, 0.0, 0.0], [1.5, 0.5, 0.5]);
        let small_a = obj(2, [0.0; 3], [0.5; 3]);
        let small_c = obj(1, [4.0; 3], [4.5; 3]);
        assert_eq!(
            object_order(&[small_b, big, small_a, small_c]),
            [1, 3, 2, 0]
        );
    }

    #[test]
    fn pairs_are_lexicographic_and_truncated() {
        let objs: Vec<_> = (0..3)
            .map(|k| obj(0, [0.0; 3], [3.0 - k as f64; 3]))
            .collect();
        assert_eq!(
            pair_order(&objs, 200),
            [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)]
        );
        let many: Vec<_> = (0..20)
            .map(|k| obj(0, [0.0; 3], [1.0 + k as f64 * 0.01; 3]))
            .collect();
        let p = pair_order(&many, MAX_PAIRS);
        assert_eq!(p.len(), 200);
        assert_eq!(p[0], (19, 18));
        assert_eq!(
            p[199],
            (9, 10),
            "10 objects x 19 partners = 190, then 10 of the 11th"
        );
    }

    #[test]
    fn one_object_pairs_with_itself_and_none_gives_nothing() {
        let toilet = obj(9, [0.0; 3], [0.4, 0.7, 0.8]);
        let p = encode_scene(&[toilet], &config());
        assert_eq!(p.len(), 1);
        assert_eq!((p[0].object_i, p[0].object_j), (9, 9));
        assert_eq!(p[0].attr_i, 1);
        assert!(encode_scene(&[], &config()).is_empty());
    }

    #[test]
    fn oriented_boxes_become_their_extent() {
        let o = SceneObject::from_oriented(0, [1.0, 2.0, 0.5], [1.0, 0.5, 0.5], [0.0, 1.0]);
        assert_eq!(o.min, [0.5, 1.0, 0.0]);
        assert_eq!(o.max, [1.5, 3.0, 1.0]);
    }

    #[test]
    fn vocabulary_ranges_do_not_overlap() {
        let v = Vocabulary { num_objects: 62 };
        assert_eq!(v.offsets(), [1, 5, 67, 4163, 4171, 4175]);
        assert_eq!(v.size(), 4237);
        let p = PairWords {
            attr_i: 3,
            object_i: 61,
            v: 4095,
            d: 7,
            attr_j: 0,
            object_j: 0,
        };
        assert_eq!(
            v.ids(&[p], Restriction::Full),
            [4, 66, 4162, 4170, 4171, 4175]
        );
        assert_eq!(v.ids(&[p], Restriction::CoOccurrence), [66, 4175]);
    }
}
