//! Convex polygons in the ground plane: the bird's-eye footprint of gravity-aligned boxes.

use glam::Vec2;

/// Signed area by the shoelace formula; positive for counter-clockwise vertices.
fn signed_area(poly: &[Vec2]) -> f32 {
    let n = poly.len();
    (0..n)
        .map(|i| poly[i].perp_dot(poly[(i + 1) % n]))
        .sum::<f32>()
        * 0.5
}

/// Area of a simple polygon, whatever its winding.
pub fn convex_polygon_area(poly: &[Vec2]) -> f32 {
    if poly.len() < 3 {
        0.0
    } else {
        signed_area(poly).abs()
    }
}

/// Intersection of two convex polygons (Sutherland–Hodgman clipping of `subject` by `clip`).
///
/// Both may be given in either winding; the result is counter-clockwise and may be empty.
pub fn convex_polygon_intersection(subject: &[Vec2], clip: &[Vec2]) -> Vec<Vec2> {
    let ccw = |p: &[Vec2]| -> Vec<Vec2> {
        let mut v = p.to_vec();
        if signed_area(&v) < 0.0 {
            v.reverse();
        }
        v
    };
    let clip = ccw(clip);
    let mut output = ccw(subject);
    for i in 0..clip.len() {
        if output.is_empty() {
            break;
        }
        let a = clip[i];
        let b = clip[(i + 1) % clip.len()];
        let edge = b - a;
        // inside = left of the directed edge a->b for a counter-clockwise clip polygon
        let side = |p: Vec2| edge.perp_dot(p - a);
        let input = std::mem::take(&mut output);
        for j in 0..input.len() {
            let cur = input[j];
            let prev = input[(j + input.len() - 1) % input.len()];
            let (sc, sp) = (side(cur), side(prev));
            if sc >= 0.0 {
                if sp < 0.0 {
                    output.push(prev + (cur - prev) * (sp / (sp - sc)));
                }
                output.push(cur);
            } else if sp >= 0.0 {
                output.push(prev + (cur - prev) * (sp / (sp - sc)));
            }
        }
    }
    output
}

/// Distance from point `p` to segment `a`-`b`.
pub fn point_segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * t)
}

/// Whether `p` lies inside or on a convex polygon of either winding.
fn contains(poly: &[Vec2], p: Vec2) -> bool {
    let n = poly.len();
    let mut pos = false;
    let mut neg = false;
    for i in 0..n {
        let c = (poly[(i + 1) % n] - poly[i]).perp_dot(p - poly[i]);
        pos |= c > 0.0;
        neg |= c < 0.0;
    }
    !(pos && neg)
}

/// Smallest distance between two convex polygons; 0 when they touch or overlap.
pub fn convex_polygon_distance(a: &[Vec2], b: &[Vec2]) -> f32 {
    if a.iter().any(|&p| contains(b, p)) || b.iter().any(|&p| contains(a, p)) {
        return 0.0;
    }
    if !convex_polygon_intersection(a, b).is_empty() {
        return 0.0;
    }
    let edge_min = |from: &[Vec2], to: &[Vec2]| {
        from.iter()
            .flat_map(|&p| {
                (0..to.len()).map(move |i| point_segment_distance(p, to[i], to[(i + 1) % to.len()]))
            })
            .fold(f32::INFINITY, f32::min)
    };
    edge_min(a, b).min(edge_min(b, a))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x: f32, y: f32, s: f32) -> Vec<Vec2> {
        vec![
            Vec2::new(x, y),
            Vec2::new(x + s, y),
            Vec2::new(x + s, y + s),
            Vec2::new(x, y + s),
        ]
    }

    #[test]
    fn overlapping_squares() {
        let i = convex_polygon_intersection(&square(0.0, 0.0, 2.0), &square(1.0, 1.0, 2.0));
        assert!((convex_polygon_area(&i) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn clockwise_input_is_accepted() {
        let mut a = square(0.0, 0.0, 2.0);
        a.reverse();
        let i = convex_polygon_intersection(&a, &square(1.0, 0.0, 2.0));
        assert!((convex_polygon_area(&i) - 2.0).abs() < 1e-6);
    }

    #[test]
    fn distance_between_apart_squares() {
        assert!(
            (convex_polygon_distance(&square(0.0, 0.0, 1.0), &square(3.0, 0.0, 1.0)) - 2.0).abs()
                < 1e-6
        );
        assert_eq!(
            convex_polygon_distance(&square(0.0, 0.0, 2.0), &square(0.5, 0.5, 0.5)),
            0.0
        );
    }
}
