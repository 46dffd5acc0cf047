//! `found_share.png` of `garvey batch --report DIR`: the cumulative share of a batch's
//! valid episodes whose target was found, against mission time, one step line per
//! planner. Read it as "by 60 s, 70 % of the episodes were over"; the line's end is the
//! success rate.
//!
//! The lines arrive as step corners that already lie inside the axes (garvey-eval's
//! `metrics::found_share_steps`); the axes leave a margin on every side of
//! [0, budget] x [0, 1], so no stroke touches, let alone crosses, the frame, and a line
//! that stays at 0 is seen above the axis rather than on it.

use crate::fonts::{FONT_NAME, register_font_once};
use crate::plots::{PALETTE, PlotError};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

/// One planner's line.
#[derive(Debug, Clone, PartialEq)]
pub struct ShareLine {
    /// The legend's words, e.g. "indirect (95 % found)".
    pub label: String,
    /// The step corners, (mission time s, share found 0..1), in time order.
    pub points: Vec<(f64, f64)>,
}

/// The picture's size in pixels.
pub const SIZE: (u32, u32) = (900, 520);

/// Draws the plot into `path` (PNG); `end_s` is the episodes' time budget.
pub fn draw_found_share(
    title: &str,
    lines: &[ShareLine],
    end_s: f64,
    path: &Path,
) -> Result<(), PlotError> {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    render(&root, title, lines, end_s)
        .and_then(|_| root.present().map_err(|e| e.to_string()))
        .map_err(|message| PlotError {
            path: path.display().to_string(),
            message,
        })
}

/// Draws the plot on `root`; returns the pixel ranges (x, y) of the area inside the axes.
pub fn render<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    lines: &[ShareLine],
    end_s: f64,
) -> Result<(Range<i32>, Range<i32>), String> {
    let _ = register_font_once();
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let x_end = end_s.max(1.0) * 1.03;
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT_NAME, 20))
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(-0.01 * x_end..x_end, -0.025..1.05)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("mission time (s)")
        .y_desc("share of episodes found")
        .y_label_formatter(&|v| format!("{:.0} %", 100.0 * v))
        .label_style((FONT_NAME, 14))
        .draw()
        .map_err(e)?;
    for (k, line) in lines.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        chart
            .draw_series(LineSeries::new(
                line.points.iter().copied(),
                colour.stroke_width(2),
            ))
            .map_err(e)?
            .label(line.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(3))
            });
    }
    if !lines.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font((FONT_NAME, 14))
            .draw()
            .map_err(e)?;
    }
    Ok(chart.plotting_area().get_pixel_range())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines() -> Vec<ShareLine> {
        let steps = |times: &[f64], n: f64| {
            let mut p = vec![(0.0, 0.0)];
            for (k, &t) in times.iter().enumerate() {
                p.push((t, k as f64 / n));
                p.push((t, (k + 1) as f64 / n));
            }
            p.push((300.0, times.len() as f64 / n));
            p
        };
        vec![
            ShareLine {
                label: "indirect (100 % found)".into(),
                points: steps(&[0.0, 5.0, 20.0, 300.0], 4.0),
            },
            ShareLine {
                label: "exhaustive (75 % found)".into(),
                points: steps(&[30.0, 90.0, 250.0], 4.0),
            },
        ]
    }

    #[test]
    fn the_lines_stay_inside_the_axes() {
        let (w, h) = SIZE;
        let mut buffer = vec![0u8; (w * h * 3) as usize];
        let (xs, ys) = {
            let root = BitMapBackend::with_buffer(&mut buffer, SIZE).into_drawing_area();
            let area = render(&root, "six seeds", &lines(), 300.0).unwrap();
            root.present().unwrap();
            area
        };
        let colours: Vec<[u8; 3]> = PALETTE[..2].iter().map(|c| [c.0, c.1, c.2]).collect();
        let (mut inside, mut outside) = (0, 0);
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                let i = 3 * (y as usize * w as usize + x as usize);
                if colours.iter().any(|c| buffer[i..i + 3] == *c) {
                    if xs.contains(&x) && ys.contains(&y) {
                        inside += 1;
                    } else {
                        outside += 1;
                    }
                }
            }
        }
        assert!(inside > 500, "{inside} line pixels drawn");
        assert_eq!(outside, 0, "line pixels outside the axes");
    }

    #[test]
    fn the_plot_is_written() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("found_share.png");
        draw_found_share("six seeds", &lines(), 300.0, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        draw_found_share("nothing", &[], 300.0, &path).unwrap();
    }
}
