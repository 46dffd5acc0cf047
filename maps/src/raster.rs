//! Label rasters: the distance transform, connected components, region outlines and the
//! links where two labelled regions touch. Shared by segmentation and rooms files; cells
//! are row-major, `width * height`, row 0 at the grid's origin.

use std::collections::{HashMap, HashSet};

/// No label.
pub(crate) const NONE: u32 = u32::MAX;

/// The 4-neighbours of cell `i` inside a `width x height` raster.
pub(crate) fn neighbours4(i: usize, width: usize, height: usize) -> impl Iterator<Item = usize> {
    let (x, y) = (i % width, i / width);
    [
        (x > 0).then(|| i - 1),
        (x + 1 < width).then(|| i + 1),
        (y > 0).then(|| i - width),
        (y + 1 < height).then(|| i + width),
    ]
    .into_iter()
    .flatten()
}

/// Squared Euclidean distance, in cells, from every cell to the nearest cell that is not
/// `open` (outside the raster counts as not open). Not-open cells get 0. Felzenszwalb &
/// Huttenlocher's separable transform: exact and linear in the cell count.
pub(crate) fn squared_distance(open: &[bool], width: usize, height: usize) -> Vec<u32> {
    // One padding cell all round makes the raster's edge an obstacle, so every padded row
    // and column has an obstacle and every value stays finite.
    let (pw, ph) = (width + 2, height + 2);
    let mut f = vec![0i64; pw * ph];
    for y in 0..height {
        for x in 0..width {
            if open[y * width + x] {
                f[(y + 1) * pw + x + 1] = i64::MAX;
            }
        }
    }
    let mut line = Vec::with_capacity(pw.max(ph));
    let mut out = vec![0i64; pw.max(ph)];
    for x in 0..pw {
        line.clear();
        line.extend((0..ph).map(|y| f[y * pw + x]));
        lower_envelope(&line, &mut out[..ph]);
        (0..ph).for_each(|y| f[y * pw + x] = out[y]);
    }
    for y in 0..ph {
        line.clear();
        line.extend_from_slice(&f[y * pw..(y + 1) * pw]);
        lower_envelope(&line, &mut out[..pw]);
        f[y * pw..(y + 1) * pw].copy_from_slice(&out[..pw]);
    }
    let mut d2 = vec![0u32; width * height];
    for y in 0..height {
        for x in 0..width {
            d2[y * width + x] = f[(y + 1) * pw + x + 1] as u32;
        }
    }
    d2
}

/// One dimension of the distance transform: `out[q] = min_p (q - p)^2 + f[p]` over the
/// finite `f[p]` (`i64::MAX` is infinite; at least one value must be finite).
fn lower_envelope(f: &[i64], out: &mut [i64]) {
    let parabolas: Vec<usize> = (0..f.len()).filter(|&p| f[p] != i64::MAX).collect();
    let mut v: Vec<usize> = Vec::with_capacity(parabolas.len());
    let mut z: Vec<f64> = Vec::with_capacity(parabolas.len() + 1);
    let meet = |q: usize, p: usize| {
        let (qf, pf) = (q as f64, p as f64);
        ((f[q] as f64 + qf * qf) - (f[p] as f64 + pf * pf)) / (2.0 * (qf - pf))
    };
    for &q in &parabolas {
        while let Some(&last) = v.last() {
            if v.len() > 1 && meet(q, last) <= z[z.len() - 1] {
                v.pop();
                z.pop();
            } else {
                break;
            }
        }
        if let Some(&last) = v.last() {
            z.push(meet(q, last));
        }
        v.push(q);
    }
    let mut k = 0;
    for (q, o) in out.iter_mut().enumerate() {
        while k < z.len() && z[k] < q as f64 {
            k += 1;
        }
        let p = v[k] as i64;
        *o = (q as i64 - p).pow(2) + f[v[k]];
    }
}

/// 4-connected components of the cells where `mask` is true: a label per cell (`NONE`
/// outside the mask) and each label's cell count, labels numbered in scan order.
pub(crate) fn components(mask: &[bool], width: usize, height: usize) -> (Vec<u32>, Vec<usize>) {
    let mut labels = vec![NONE; mask.len()];
    let mut sizes = Vec::new();
    let mut stack = Vec::new();
    for start in 0..mask.len() {
        if !mask[start] || labels[start] != NONE {
            continue;
        }
        let label = sizes.len() as u32;
        let mut size = 0;
        labels[start] = label;
        stack.push(start);
        while let Some(i) = stack.pop() {
            size += 1;
            for n in neighbours4(i, width, height) {
                if mask[n] && labels[n] == NONE {
                    labels[n] = label;
                    stack.push(n);
                }
            }
        }
        sizes.push(size);
    }
    (labels, sizes)
}

/// Every pair of different labels that are 4-neighbours, once per touching cell pair:
/// `(lower label, higher label, cell of one, cell of the other)`.
pub(crate) fn touching_pairs(
    labels: &[u32],
    width: usize,
    height: usize,
) -> impl Iterator<Item = (u32, u32, usize, usize)> + '_ {
    (0..labels.len()).flat_map(move |i| {
        let a = labels[i];
        let right = (i % width + 1 < width).then(|| i + 1);
        let up = (i / width + 1 < height).then(|| i + width);
        [right, up].into_iter().flatten().filter_map(move |n| {
            let b = labels[n];
            (a != NONE && b != NONE && a != b).then(|| (a.min(b), a.max(b), i, n))
        })
    })
}

/// Where two labelled regions touch: one entry per 8-connected piece of the cells on
/// either side of their shared border.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Link {
    /// The lower label.
    pub a: u32,
    /// The higher label.
    pub b: u32,
    /// The cells on both sides of this piece of border.
    pub cells: Vec<usize>,
}

/// The links between all pairs of touching labels.
pub(crate) fn links(labels: &[u32], width: usize, height: usize) -> Vec<Link> {
    let mut by_pair: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (a, b, i, n) in touching_pairs(labels, width, height) {
        by_pair.entry((a, b)).or_default().extend([i, n]);
    }
    let mut pairs: Vec<_> = by_pair.into_iter().collect();
    pairs.sort_unstable_by_key(|(pair, _)| *pair);
    let mut out = Vec::new();
    for ((a, b), mut cells) in pairs {
        cells.sort_unstable();
        cells.dedup();
        for piece in pieces8(&cells, width) {
            out.push(Link { a, b, cells: piece });
        }
    }
    out
}

/// 8-connected pieces of a sorted set of cells.
fn pieces8(cells: &[usize], width: usize) -> Vec<Vec<usize>> {
    let set: HashSet<usize> = cells.iter().copied().collect();
    let mut seen = HashSet::new();
    let mut out = Vec::new();
    for &start in cells {
        if !seen.insert(start) {
            continue;
        }
        let mut piece = vec![start];
        let mut k = 0;
        while k < piece.len() {
            let (x, y) = ((piece[k] % width) as i64, (piece[k] / width) as i64);
            for (dx, dy) in [
                (-1, -1),
                (0, -1),
                (1, -1),
                (-1, 0),
                (1, 0),
                (-1, 1),
                (0, 1),
                (1, 1),
            ] {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= width as i64 {
                    continue;
                }
                let n = ny as usize * width + nx as usize;
                if set.contains(&n) && seen.insert(n) {
                    piece.push(n);
                }
            }
            k += 1;
        }
        piece.sort_unstable();
        out.push(piece);
    }
    out
}

/// A cell corner, in cells from the grid's origin.
pub(crate) type Corner = (i32, i32);

/// The outer outline of each label `0..count`'s cells, counter-clockwise, in cell corners,
/// collinear corners removed. Holes (furniture) lie inside the outline; cells that touch
/// only at a corner count as apart (4-connectivity). A label with no cells has no corners.
pub(crate) fn outlines(
    labels: &[u32],
    width: usize,
    height: usize,
    count: usize,
) -> Vec<Vec<Corner>> {
    let mut edges: Vec<Vec<(Corner, Corner)>> = vec![Vec::new(); count];
    let at = |x: i64, y: i64| {
        if x >= 0 && y >= 0 && (x as usize) < width && (y as usize) < height {
            labels[y as usize * width + x as usize]
        } else {
            NONE
        }
    };
    for (i, &l) in labels.iter().enumerate() {
        if l == NONE || l as usize >= count {
            continue;
        }
        let (x, y) = ((i % width) as i64, (i / width) as i64);
        let (x0, y0, x1, y1) = (x as i32, y as i32, x as i32 + 1, y as i32 + 1);
        // The region lies to the left of each edge, so outer outlines run counter-clockwise.
        let sides = [
            (at(x, y - 1), ((x0, y0), (x1, y0))),
            (at(x + 1, y), ((x1, y0), (x1, y1))),
            (at(x, y + 1), ((x1, y1), (x0, y1))),
            (at(x - 1, y), ((x0, y1), (x0, y0))),
        ];
        for (neighbour, edge) in sides {
            if neighbour != l {
                edges[l as usize].push(edge);
            }
        }
    }
    edges.iter().map(|e| outer_loop(e)).collect()
}

/// The boundary loop of largest area among `edges` (each region-on-the-left), simplified.
fn outer_loop(edges: &[(Corner, Corner)]) -> Vec<Corner> {
    let mut starting: HashMap<Corner, Vec<usize>> = HashMap::with_capacity(edges.len());
    for (k, e) in edges.iter().enumerate() {
        starting.entry(e.0).or_default().push(k);
    }
    let mut used = vec![false; edges.len()];
    let mut best: (i64, Vec<Corner>) = (0, Vec::new());
    for start in 0..edges.len() {
        if used[start] {
            continue;
        }
        let mut corners = Vec::new();
        let mut e = start;
        loop {
            used[e] = true;
            corners.push(edges[e].0);
            e = successor(edges, &starting, e);
            if e == start {
                break;
            }
        }
        let area = twice_area(&corners);
        if area > best.0 {
            best = (area, corners);
        }
    }
    simplify(best.1)
}

/// The edge after `e`: the only one leaving its end, or at a corner where two leave (cells
/// touching diagonally) the left turn, which keeps hugging the cell just passed.
fn successor(
    edges: &[(Corner, Corner)],
    starting: &HashMap<Corner, Vec<usize>>,
    e: usize,
) -> usize {
    let (a, b) = edges[e];
    let next = &starting[&b];
    if next.len() == 1 {
        return next[0];
    }
    let left = (-(b.1 - a.1), b.0 - a.0);
    *next
        .iter()
        .find(|&&n| {
            let (c, d) = edges[n];
            (d.0 - c.0, d.1 - c.1) == left
        })
        .unwrap_or(&next[0])
}

/// Twice the signed area (shoelace), positive counter-clockwise.
fn twice_area(corners: &[Corner]) -> i64 {
    let n = corners.len();
    (0..n)
        .map(|i| {
            let (p, q) = (corners[i], corners[(i + 1) % n]);
            p.0 as i64 * q.1 as i64 - q.0 as i64 * p.1 as i64
        })
        .sum()
}

/// Drops corners that lie on a straight run.
fn simplify(corners: Vec<Corner>) -> Vec<Corner> {
    let n = corners.len();
    (0..n)
        .filter(|&i| {
            let (p, c, q) = (corners[(i + n - 1) % n], corners[i], corners[(i + 1) % n]);
            let cross =
                (c.0 - p.0) as i64 * (q.1 - c.1) as i64 - (c.1 - p.1) as i64 * (q.0 - c.0) as i64;
            cross != 0
        })
        .map(|i| corners[i])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_transform_is_exact_on_a_small_room() {
        // 5 x 3 open raster: the middle cell is 2 cells from the padding above and below.
        let open = vec![true; 15];
        let d2 = squared_distance(&open, 5, 3);
        assert_eq!(d2[7], 4, "centre (2,1): 2 cells to the edge");
        assert_eq!(d2[0], 1);
        let mut open = vec![true; 25];
        open[12] = false;
        let d2 = squared_distance(&open, 5, 5);
        assert_eq!(d2[12], 0);
        assert_eq!(d2[6], 2, "diagonal neighbour of the obstacle");
    }

    #[test]
    fn distance_transform_matches_brute_force() {
        let (w, h) = (9, 7);
        let open: Vec<bool> = (0..w * h).map(|i| (i * 7 + i / 5) % 11 != 0).collect();
        let d2 = squared_distance(&open, w, h);
        for i in 0..w * h {
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            let mut best = i64::MAX;
            for py in -1..=h as i64 {
                for px in -1..=w as i64 {
                    let inside = px >= 0 && py >= 0 && px < w as i64 && py < h as i64;
                    if !inside || !open[py as usize * w + px as usize] {
                        best = best.min((px - x).pow(2) + (py - y).pow(2));
                    }
                }
            }
            let expected = if open[i] { best } else { 0 };
            assert_eq!(d2[i] as i64, expected, "cell {i}");
        }
    }

    #[test]
    fn components_are_four_connected() {
        // Diagonal cells are two components.
        let mask = [true, false, false, true];
        let (labels, sizes) = components(&mask, 2, 2);
        assert_eq!(sizes, vec![1, 1]);
        assert_eq!(labels, vec![0, NONE, NONE, 1]);
    }

    #[test]
    fn outline_of_an_l_shape_with_a_hole() {
        // 4 x 3, label 0 everywhere but (3,2) and a hole at (1,1).
        let mut labels = vec![0u32; 12];
        labels[11] = NONE;
        labels[5] = NONE;
        let outline = &outlines(&labels, 4, 3, 1)[0];
        assert_eq!(
            outline,
            &vec![(0, 0), (4, 0), (4, 2), (3, 2), (3, 3), (0, 3)]
        );
    }

    #[test]
    fn outline_keeps_to_one_cell_at_a_diagonal_touch() {
        let labels = vec![0, NONE, NONE, 0];
        let outline = &outlines(&labels, 2, 2, 1)[0];
        assert_eq!(outline.len(), 4, "one unit square, not both: {outline:?}");
    }

    #[test]
    fn links_are_split_into_pieces() {
        // Two labels side by side, touching in rows 0 and 2 but not row 1.
        let labels = vec![0, 1, 0, NONE, 0, 1];
        let found = links(&labels, 2, 3);
        assert_eq!(found.len(), 2);
        assert_eq!(found[0].cells, vec![0, 1]);
        assert_eq!(found[1].cells, vec![4, 5]);
    }
}
