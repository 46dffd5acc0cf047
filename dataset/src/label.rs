//! `label_dimension/ID.txt`: one object per line, as the Frustum PointNets toolbox
//! writes it and its `sunrgbd_utils.SUNObject3d` reads it.
//!
//! ```text
//! classname xmin ymin w2d h2d cx cy cz c1 c2 c3 ox oy              (13 tokens)
//! classname xmin ymin w2d h2d cx cy cz c1 c2 c3 b1 b2 b3 b4 ox oy  (17 tokens)
//! ```
//! - `xmin ymin w2d h2d`: the 2D box in image pixels (left, top, width, height).
//! - `cx cy cz`: the 3D box centre in upright depth coordinates (x right, y forward, z up).
//! - `c1 c2 c3`: *half* extents `w, l, h`. `l` (c2) runs along the orientation vector,
//!   `w` (c1) across it in the ground plane, `h` (c3) up. Frustum PointNets builds the
//!   corners as `x = ±l, y = ±w, z = ±h`, rotated by `rotz(-heading)`.
//! - `ox oy`: the orientation vector in the ground plane; `heading = -atan2(oy, ox)`,
//!   so the box's length axis points along `(ox, oy)`.
//! - `b1..b4`: 4 basis numbers some exports insert; kept, but unused.
//!
//! In garvey's [`OrientedBox`] terms: `center = (cx, cy, cz)`,
//! `half_extents = (c2, c1, c3)` (length along the box's own x, width along its y,
//! height), and `yaw = atan2(oy, ox) = -heading`.

use crate::error::{DatasetError, Result};
use crate::skips::SkipReport;
use crate::text::{finite_f32s, push_floats, token_lines};
use garvey_core::geometry::OrientedBox;
use glam::{Vec2, Vec3};
use std::path::Path;

/// One labelled object of a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectLabel {
    /// Object class name as written in the file (no whitespace).
    pub classname: String,
    /// 2D box in image pixels: xmin, ymin, width, height.
    pub bbox_2d: [f32; 4],
    /// Centre of the 3D box in upright depth coordinates, metres.
    pub centroid: Vec3,
    /// The file's `c1 c2 c3`: half width (across the heading), half length (along the
    /// heading) and half height, metres.
    pub half_extents: Vec3,
    /// The file's `ox oy`: the direction of the box's length axis in the ground plane.
    pub orientation: Vec2,
    /// The 4 basis numbers of the 17-token variant; `None` for the 13-token variant.
    pub basis: Option<[f32; 4]>,
}

impl ObjectLabel {
    /// Frustum PointNets' heading angle: `-atan2(oy, ox)`, radians.
    pub fn heading(&self) -> f32 {
        -self.orientation.y.atan2(self.orientation.x)
    }

    /// The 3D box as garvey's gravity-aligned box, in upright depth coordinates.
    pub fn to_oriented_box(&self) -> OrientedBox {
        OrientedBox {
            center: self.centroid,
            half_extents: Vec3::new(
                self.half_extents.y,
                self.half_extents.x,
                self.half_extents.z,
            ),
            yaw: self.orientation.y.atan2(self.orientation.x),
        }
    }

    /// A label from a box in upright depth coordinates (13-token variant). The
    /// orientation vector is the unit vector along the box's x (length) axis.
    pub fn from_oriented_box(
        classname: impl Into<String>,
        bbox_2d: [f32; 4],
        b: &OrientedBox,
    ) -> Self {
        let (s, c) = b.yaw.sin_cos();
        Self {
            classname: classname.into(),
            bbox_2d,
            centroid: b.center,
            half_extents: Vec3::new(b.half_extents.y, b.half_extents.x, b.half_extents.z),
            orientation: Vec2::new(c, s),
            basis: None,
        }
    }

    /// Why this label cannot be written as one line of the layout, if it cannot.
    pub fn problem(&self) -> Option<String> {
        if self.classname.is_empty() || self.classname.contains(char::is_whitespace) {
            return Some(format!(
                "class name '{}' must be one word without whitespace",
                self.classname
            ));
        }
        let mut nums: Vec<f32> = self.bbox_2d.to_vec();
        nums.extend(self.centroid.to_array());
        nums.extend(self.half_extents.to_array());
        nums.extend(self.orientation.to_array());
        nums.extend(self.basis.iter().flatten());
        if nums.iter().any(|v| !v.is_finite()) {
            return Some(format!("'{}' has a non-finite number", self.classname));
        }
        if self.half_extents.cmplt(Vec3::ZERO).any() {
            return Some(format!(
                "'{}' has a negative size {}",
                self.classname, self.half_extents
            ));
        }
        if self.bbox_2d[2] < 0.0 || self.bbox_2d[3] < 0.0 {
            return Some(format!("'{}' has a negative 2D box size", self.classname));
        }
        None
    }

    /// One line of a label file, without the newline (bit-exact on reading back).
    pub fn to_line(&self) -> String {
        let mut s = String::with_capacity(128);
        s.push_str(&self.classname);
        s.push(' ');
        let mut nums: Vec<f32> = self.bbox_2d.to_vec();
        nums.extend(self.centroid.to_array());
        nums.extend(self.half_extents.to_array());
        nums.extend(self.basis.iter().flatten());
        nums.extend(self.orientation.to_array());
        push_floats(&mut s, &nums);
        s
    }
}

/// A label with the 1-based line it came from, for error messages further on.
#[derive(Debug, Clone, PartialEq)]
pub struct NumberedLabel {
    /// 1-based line in the label file.
    pub line: usize,
    /// The label.
    pub label: ObjectLabel,
}

/// Parses a whole label file, keeping line numbers; `path` names it in errors.
pub fn parse_labels_numbered(text: &str, path: &Path) -> Result<Vec<NumberedLabel>> {
    token_lines(text)
        .map(|(line, tokens)| {
            parse_label_tokens(&tokens, path, line).map(|label| NumberedLabel { line, label })
        })
        .collect()
}

/// Parses a label file, leaving out the lines that do not parse (a wrong token count, a
/// bad or non-finite number): each is counted in `skips` with its file, line and reason.
pub fn parse_labels_lenient(text: &str, path: &Path, skips: &mut SkipReport) -> Vec<NumberedLabel> {
    let mut out = Vec::new();
    for (line, tokens) in token_lines(text) {
        match parse_label_tokens(&tokens, path, line) {
            Ok(label) => out.push(NumberedLabel { line, label }),
            Err(e) => skips.malformed_label(&e),
        }
    }
    out
}

/// Parses a whole label file; `path` names it in errors.
pub fn parse_labels(text: &str, path: &Path) -> Result<Vec<ObjectLabel>> {
    Ok(parse_labels_numbered(text, path)?
        .into_iter()
        .map(|n| n.label)
        .collect())
}

/// The text of a label file.
pub fn labels_to_text(labels: &[ObjectLabel]) -> String {
    let mut s = String::with_capacity(labels.len() * 96);
    for l in labels {
        s.push_str(&l.to_line());
        s.push('\n');
    }
    s
}

fn parse_label_tokens(tokens: &[&str], path: &Path, line: usize) -> Result<ObjectLabel> {
    if tokens.len() != 13 && tokens.len() != 17 {
        return Err(DatasetError::parse(
            path,
            line,
            None,
            format!(
                "expected 13 tokens (classname xmin ymin w2d h2d cx cy cz c1 c2 c3 ox oy) \
                 or 17 (with 4 basis numbers before ox oy), found {}",
                tokens.len()
            ),
        ));
    }
    let bbox_2d = finite_f32s::<4>(path, line, tokens, 1)?;
    let centroid = Vec3::from_array(finite_f32s::<3>(path, line, tokens, 5)?);
    let half_extents = Vec3::from_array(finite_f32s::<3>(path, line, tokens, 8)?);
    let (basis, o_at) = if tokens.len() == 17 {
        (Some(finite_f32s::<4>(path, line, tokens, 11)?), 15)
    } else {
        (None, 11)
    };
    let orientation = Vec2::from_array(finite_f32s::<2>(path, line, tokens, o_at)?);
    for (i, v) in half_extents.to_array().iter().enumerate() {
        if *v < 0.0 {
            return Err(DatasetError::parse(
                path,
                line,
                Some(9 + i),
                format!("box size c{} = {v} is negative", i + 1),
            ));
        }
    }
    for i in [2, 3] {
        if bbox_2d[i] < 0.0 {
            return Err(DatasetError::parse(
                path,
                line,
                Some(2 + i),
                format!(
                    "2D box {} = {} is negative",
                    ["", "", "w2d", "h2d"][i],
                    bbox_2d[i]
                ),
            ));
        }
    }
    Ok(ObjectLabel {
        classname: tokens[0].to_string(),
        bbox_2d,
        centroid,
        half_extents,
        orientation,
        basis,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::FRAC_PI_2;

    /// The corners exactly as Frustum PointNets' `compute_box_3d` builds them:
    /// `x = ±l, y = ±w, z = ±h`, rotated by `rotz(-heading)`, plus the centroid.
    fn frustum_pointnets_corners(l: &ObjectLabel) -> Vec<Vec3> {
        let (w, len, h) = (l.half_extents.x, l.half_extents.y, l.half_extents.z);
        let xs = [-len, len, len, -len, -len, len, len, -len];
        let ys = [w, w, -w, -w, w, w, -w, -w];
        let zs = [h, h, h, h, -h, -h, -h, -h];
        let (s, c) = (-l.heading()).sin_cos();
        (0..8)
            .map(|i| Vec3::new(c * xs[i] - s * ys[i], s * xs[i] + c * ys[i], zs[i]) + l.centroid)
            .collect()
    }

    fn same_corner_sets(a: &[Vec3], b: &[Vec3]) -> bool {
        a.iter().all(|p| b.iter().any(|q| p.distance(*q) < 1e-5))
            && b.iter().all(|p| a.iter().any(|q| p.distance(*q) < 1e-5))
    }

    #[test]
    fn reads_both_variants() {
        let text = "bed 10 20 300 200 0.5 2.5 -0.6 0.8 1.05 0.46 0.0 1.0\n\n\
                    chair 1 2 3 4 -1 3 -0.8 0.3 0.3 0.4 0.1 0.2 0.3 0.4 0.6 -0.8\n";
        let labels = parse_labels(text, Path::new("label_dimension/000001.txt")).unwrap();
        assert_eq!(labels.len(), 2);
        assert_eq!(labels[0].classname, "bed");
        assert_eq!(labels[0].bbox_2d, [10.0, 20.0, 300.0, 200.0]);
        assert_eq!(labels[0].half_extents, Vec3::new(0.8, 1.05, 0.46));
        assert_eq!(labels[0].basis, None);
        assert!((labels[0].heading() + FRAC_PI_2).abs() < 1e-6);
        assert_eq!(labels[1].basis, Some([0.1, 0.2, 0.3, 0.4]));
        assert_eq!(labels[1].orientation, Vec2::new(0.6, -0.8));
        // line numbers count the blank line
        let numbered = parse_labels_numbered(text, Path::new("x")).unwrap();
        assert_eq!(numbered[1].line, 3);
    }

    #[test]
    fn box_mapping_matches_known_corners() {
        // Length (c2 = 1.0) along +y, width (c1 = 0.3) along x, height (c3 = 0.5).
        let l = parse_labels("bed 0 0 1 1 1 2 0.5 0.3 1.0 0.5 0 1\n", Path::new("x"))
            .unwrap()
            .remove(0);
        let b = l.to_oriented_box();
        let aabb = b.aabb();
        assert!(
            aabb.min.distance(Vec3::new(0.7, 1.0, 0.0)) < 1e-6,
            "{aabb:?}"
        );
        assert!(
            aabb.max.distance(Vec3::new(1.3, 3.0, 1.0)) < 1e-6,
            "{aabb:?}"
        );
        assert!(same_corner_sets(
            &b.corners(),
            &frustum_pointnets_corners(&l)
        ));
    }

    #[test]
    fn box_mapping_agrees_with_frustum_pointnets_at_any_heading() {
        for k in 0..16 {
            let a = k as f32 * 0.41 - 3.0;
            let l = ObjectLabel {
                classname: "desk".into(),
                bbox_2d: [0.0; 4],
                centroid: Vec3::new(0.3, 2.0, -0.4),
                half_extents: Vec3::new(0.35, 0.7, 0.37),
                orientation: Vec2::new(a.cos(), a.sin()) * 0.9,
                basis: None,
            };
            let b = l.to_oriented_box();
            assert!(
                same_corner_sets(&b.corners(), &frustum_pointnets_corners(&l)),
                "angle {a}"
            );
            // and back
            let back = ObjectLabel::from_oriented_box("desk", [0.0; 4], &b);
            assert!(same_corner_sets(
                &back.to_oriented_box().corners(),
                &b.corners()
            ));
            assert!((back.heading() - l.heading()).abs() < 1e-5);
        }
    }

    #[test]
    fn bad_lines_name_file_line_and_token() {
        let p = Path::new("label_dimension/000042.txt");
        let err = |t: &str| parse_labels(t, p).unwrap_err().to_string();
        let e = err("bed 1 2 3 4 5 6 7 8 9 10 11\n");
        assert!(
            e.starts_with("label_dimension/000042.txt:1:") && e.contains("found 12"),
            "{e}"
        );
        let e = err("\nbed 1 2 3 4 5 6 7 -0.5 9 10 11 12\n");
        assert!(
            e.starts_with("label_dimension/000042.txt:2: token 9:"),
            "{e}"
        );
        assert!(e.contains("negative"), "{e}");
        let e = err("bed 1 2 3 4 5 6 7 8 inf 10 11 12\n");
        assert!(
            e.starts_with("label_dimension/000042.txt:1: token 10:") && e.contains("finite"),
            "{e}"
        );
        let e = err("bed 1 2 3 4 5 NaN 7 8 9 10 11 12\n");
        assert!(e.contains("token 7") && e.contains("finite"), "{e}");
        let e = err("bed 1 2 3 4 5 6 7 8 9 10 11 twelve\n");
        assert!(e.contains("token 13") && e.contains("not a number"), "{e}");
        let e = err("bed 1 2 -3 4 5 6 7 8 9 10 11 12\n");
        assert!(e.contains("token 4") && e.contains("w2d"), "{e}");
    }

    #[test]
    fn lenient_parsing_counts_malformed_lines_and_keeps_the_rest() {
        let p = Path::new("label/000007.txt");
        // Line 2: 17 tokens whose basis holds a word; line 3: a class name with a space
        // (18 tokens); line 4: a NaN centroid.
        let text = "bed 0 0 1 1 0 2 0 1 1 1 1 0\n\
                    chair 1 2 3 4 -1 3 -0.8 0.3 0.3 0.4 0.1 oops 0.3 0.4 0.6 -0.8\n\
                    night stand 1 2 3 4 -1 3 -0.8 0.3 0.3 0.4 0.1 0.2 0.3 0.4 0.6 -0.8\n\
                    desk 0 0 1 1 nan 2 0 1 1 1 1 0\n\
                    chair 1 2 3 4 -1 3 -0.8 0.3 0.3 0.4 0.1 0.2 0.3 0.4 0.6 -0.8\n";
        let mut skips = SkipReport::default();
        let labels = parse_labels_lenient(text, p, &mut skips);
        let kept: Vec<(usize, &str)> = labels
            .iter()
            .map(|n| (n.line, n.label.classname.as_str()))
            .collect();
        assert_eq!(kept, [(1, "bed"), (5, "chair")]);
        assert_eq!(skips.malformed_labels.count, 3);
        let first = &skips.malformed_labels.first;
        assert!(
            first.starts_with("label/000007.txt:2: token 13:") && first.contains("oops"),
            "{first}"
        );
        // The strict reader still stops at the first.
        assert!(parse_labels(text, p).is_err());
    }

    #[test]
    fn lines_round_trip_bit_exactly() {
        let l = ObjectLabel {
            classname: "night_stand".into(),
            bbox_2d: [12.5, 0.1, 33.333_332, 1e-3],
            centroid: Vec3::new(-1.234_567_9, 3.111_592_7, -0.000_001_2),
            half_extents: Vec3::new(0.250_000_03, 1.0 / 3.0, 0.0),
            orientation: Vec2::new(0.6, -0.8),
            basis: Some([0.1, -0.2, 1e-30, 7.0]),
        };
        let back = parse_labels(&labels_to_text(std::slice::from_ref(&l)), Path::new("x")).unwrap();
        assert_eq!(back, vec![l.clone()]);
        let l13 = ObjectLabel { basis: None, ..l };
        let back =
            parse_labels(&labels_to_text(std::slice::from_ref(&l13)), Path::new("x")).unwrap();
        assert_eq!(back, vec![l13]);
    }
}
