//! The report's time plots: `beliefs.png` (each visited room's scene belief over time) and
//! `target.png` (the probability of the target per room over time), drawn with plotters.
//!
//! plotters does not clip a series to its axes, so what is drawn is first fitted to them
//! by pure helpers ([`time_axis_s`], [`probability_line`]): the time axis runs to the
//! latest sample, not just to the mission's `time_s` (a found mission's time is the
//! target frame's stamp, and samples go on after it), and probabilities are clamped to
//! 0..1 with non-finite ones left out.

use crate::fonts::{FONT_NAME, register_font_once};
use crate::report::MissionReport;
use garvey_core::taxonomy::Taxonomy;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

/// Why a plot could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("drawing {path}: {message}")]
pub struct PlotError {
    /// The output file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

fn ensure_font() {
    // A font that fails to load leaves plotters' text drawing to report it per call.
    let _ = register_font_once();
}

/// A palette of distinguishable line colours.
pub(crate) const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// A plot's time axis, seconds: from 0 (or an earlier sample) to the mission's end or the
/// latest sample, whichever is later, and at least 1 s long.
pub(crate) fn time_axis_s(times: impl Iterator<Item = f64>, end_s: f64) -> Range<f64> {
    let (mut lo, mut hi) = (0.0f64, end_s);
    for t in times.filter(|t| t.is_finite()) {
        lo = lo.min(t);
        hi = hi.max(t);
    }
    lo..hi.max(lo + 1.0)
}

/// A probability line that stays inside `time` x 0..1: samples with a non-finite time or
/// value left out, the rest clamped to the axes.
pub(crate) fn probability_line(
    samples: impl Iterator<Item = (f64, f32)>,
    time: &Range<f64>,
) -> Vec<(f64, f32)> {
    samples
        .filter(|(t, p)| t.is_finite() && p.is_finite())
        .map(|(t, p)| (t.clamp(time.start, time.end), p.clamp(0.0, 1.0)))
        .collect()
}

/// The line of scene class `class` in one room's belief samples (a sample too short to
/// hold the class, from a model with fewer classes, is left out).
fn belief_line(series: &[(f64, &Vec<f32>)], class: usize, time: &Range<f64>) -> Vec<(f64, f32)> {
    let samples = series
        .iter()
        .filter_map(|(t, p)| p.get(class).map(|v| (*t, *v)));
    probability_line(samples, time)
}

/// Draws `beliefs.png`: one panel per room that received evidence, with the probability
/// over time of the room's true class and of the (at most four) classes that were ever
/// most probable.
pub fn draw_beliefs(
    report: &MissionReport,
    taxonomy: &Taxonomy,
    path: &Path,
) -> Result<(), PlotError> {
    ensure_font();
    let err = |m: String| PlotError {
        path: path.display().to_string(),
        message: m,
    };
    let mut per_room: BTreeMap<u16, Vec<(f64, &Vec<f32>)>> = BTreeMap::new();
    for b in &report.trace.beliefs {
        per_room
            .entry(b.room)
            .or_default()
            .push((b.time_s, &b.probabilities));
    }
    let panels = per_room.len().max(1);
    let cols = panels.min(2);
    let rows = panels.div_ceil(cols);
    let root = BitMapBackend::new(path, (760 * cols as u32, 300 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    if per_room.is_empty() {
        root.draw(&Text::new(
            "no room received scene evidence",
            (40, 140),
            (FONT_NAME, 22).into_font(),
        ))
        .map_err(|e| err(e.to_string()))?;
        return root.present().map_err(|e| err(e.to_string()));
    }
    let time = time_axis_s(report.trace.beliefs.iter().map(|b| b.time_s), report.time_s);
    for (area, (room, series)) in root.split_evenly((rows, cols)).iter().zip(&per_room) {
        let truth = report
            .rooms
            .iter()
            .find(|r| r.id == *room)
            .and_then(|r| r.true_class.clone());
        // Classes worth drawing: the true one and every class that was top-1 at some time.
        let mut classes: Vec<usize> = Vec::new();
        if let Some(t) = truth.as_deref().and_then(|t| taxonomy.scene_id(t).ok()) {
            classes.push(t.0 as usize);
        }
        for (_, p) in series {
            let top = p
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .map(|(i, _)| i)
                .unwrap_or(0);
            if !classes.contains(&top) && classes.len() < 5 {
                classes.push(top);
            }
        }
        let title = format!("room {room} (true: {})", truth.as_deref().unwrap_or("?"));
        let mut chart = ChartBuilder::on(area)
            .caption(title, (FONT_NAME, 18))
            .margin(10)
            .x_label_area_size(32)
            .y_label_area_size(44)
            .build_cartesian_2d(time.clone(), 0.0f32..1.0f32)
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("mission time (s)")
            .y_desc("P(class)")
            .label_style((FONT_NAME, 13))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        for (k, class) in classes.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let name = taxonomy.scenes()[*class].clone();
            let is_true = truth.as_deref() == Some(name.as_str());
            let label = if is_true {
                format!("{name} (true)")
            } else {
                name
            };
            let points = belief_line(series, *class, &time);
            let width = if is_true { 3 } else { 2 };
            chart
                .draw_series(LineSeries::new(points, colour.stroke_width(width)))
                .map_err(|e| err(e.to_string()))?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT_NAME, 13))
            .draw()
            .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))
}

/// Draws `target.png`: the probability that the target is in each room, over time, with
/// the moment it was found marked.
pub fn draw_target(report: &MissionReport, path: &Path) -> Result<(), PlotError> {
    ensure_font();
    let err = |m: String| PlotError {
        path: path.display().to_string(),
        message: m,
    };
    let root = BitMapBackend::new(path, (1000, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let mut per_room: BTreeMap<u16, Vec<(f64, f32)>> = BTreeMap::new();
    for s in &report.trace.samples {
        for (room, p) in &s.target_rooms {
            per_room.entry(*room).or_default().push((s.time_s, *p));
        }
    }
    let time = time_axis_s(report.trace.samples.iter().map(|s| s.time_s), report.time_s);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("P({} in room) over time", report.target),
            (FONT_NAME, 20),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(48)
        .build_cartesian_2d(time.clone(), 0.0f32..1.0f32)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("mission time (s)")
        .y_desc("probability")
        .label_style((FONT_NAME, 14))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for (k, (room, points)) in per_room.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        let class = report
            .rooms
            .iter()
            .find(|r| r.id == *room)
            .and_then(|r| r.true_class.clone())
            .unwrap_or_default();
        let points = probability_line(points.iter().copied(), &time);
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(2)))
            .map_err(|e| err(e.to_string()))?
            .label(format!("room {room} {class}"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(3))
            });
    }
    if let Some(f) = report
        .found_at
        .filter(|f| (time.start..=time.end).contains(&f.time_s))
    {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(f.time_s, 0.0), (f.time_s, 1.0)],
                BLACK.stroke_width(2),
            )))
            .map_err(|e| err(e.to_string()))?
            .label("found")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(2)));
    }
    if !per_room.is_empty() || report.found_at.is_some() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT_NAME, 13))
            .draw()
            .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::report::{MissionReport, RoomSummary, WallClock};
    use crate::trace::{BeliefSample, FoundAt, MissionTrace, TraceSample};
    use garvey_core::ecs::MissionOutcome;
    use garvey_core::frames::Pose2;

    /// A small synthetic report: two rooms, beliefs converging, target found at 40 s.
    pub(crate) fn synthetic_report() -> MissionReport {
        let mut trace = MissionTrace::default();
        for i in 0..50 {
            let t = i as f64;
            let mut p = vec![0.01f32; 21];
            p[12] = 0.2 + 0.6 * (i as f32 / 50.0);
            p[0] = 0.3 - 0.2 * (i as f32 / 50.0);
            trace.beliefs.push(BeliefSample {
                time_s: t,
                room: 0,
                probabilities: p.clone(),
                class: None,
            });
            p.swap(12, 2);
            trace.beliefs.push(BeliefSample {
                time_s: t,
                room: 1,
                probabilities: p,
                class: None,
            });
            trace.samples.push(TraceSample {
                time_s: t,
                frame: true,
                pose: Pose2::new(t as f32 * 0.1, 1.0, 0.0),
                pan_rad: 0.0,
                tilt_rad: -0.2,
                distance_m: t * 0.1,
                room: Some(0),
                target_rooms: [(0, 0.3 + 0.01 * i as f32), (1, 0.6 - 0.01 * i as f32)]
                    .into_iter()
                    .collect(),
                objects: i,
                linear_mps: 0.3,
                angular_rps: 0.0,
                stop_reason: None,
            });
        }
        trace.found = Some(FoundAt {
            time_s: 40.0,
            position: [1.0, 2.0, 0.8],
            confidence: 0.9,
        });
        MissionReport {
            map: None,
            target_source: None,
            unseeable_surfaces: vec![],
            scenario: "synthetic".into(),
            seed: 1,
            target: "keys".into(),
            outcome: MissionOutcome::Found { time_s: 40.0 },
            found: true,
            time_s: 49.0,
            path_m: 4.9,
            collisions: 0,
            rooms: vec![
                RoomSummary {
                    id: 0,
                    true_class: Some("kitchen".into()),
                    believed_class: Some("kitchen".into()),
                    confidence: 0.8,
                    frames: 50,
                    class_changes: 0,
                    visited: true,
                },
                RoomSummary {
                    id: 1,
                    true_class: Some("living_room".into()),
                    believed_class: Some("living_room".into()),
                    confidence: 0.8,
                    frames: 50,
                    class_changes: 0,
                    visited: true,
                },
            ],
            room_accuracy: Some(1.0),
            room_accuracy_seen: Some(1.0),
            objects: vec![],
            object_census: None,
            target_position: Some([1.0, 2.0, 0.8]),
            target_reachable: Some(true),
            found_at: trace.found,
            found_true_target: Some(true),
            pass: vec![],
            passed: true,
            wall: WallClock::default(),
            trace,
        }
    }

    /// Belief samples after the mission's `time_s` (a found mission ends at the target
    /// frame's stamp), out-of-range and short probability vectors: every point drawn lies
    /// within the axes, and the axis reaches the last sample.
    #[test]
    fn belief_lines_stay_inside_their_axes() {
        let mut report = synthetic_report();
        let late = report.time_s + 6.0;
        report.trace.beliefs.push(BeliefSample {
            time_s: late,
            room: 0,
            probabilities: vec![1.2; 21],
            class: None,
        });
        report.trace.beliefs.push(BeliefSample {
            time_s: late,
            room: 0,
            probabilities: vec![f32::NAN, -0.5, 0.3],
            class: None,
        });
        let time = time_axis_s(report.trace.beliefs.iter().map(|b| b.time_s), report.time_s);
        assert_eq!(time, 0.0..late);
        let series: Vec<(f64, &Vec<f32>)> = report
            .trace
            .beliefs
            .iter()
            .filter(|b| b.room == 0)
            .map(|b| (b.time_s, &b.probabilities))
            .collect();
        for class in [0, 1, 12] {
            let line = belief_line(&series, class, &time);
            assert!(!line.is_empty());
            for (t, p) in &line {
                assert!((time.start..=time.end).contains(t), "class {class}: t {t}");
                assert!((0.0..=1.0).contains(p), "class {class}: p {p}");
            }
        }
        // The NaN sample is left out; the short one cannot hold class 12.
        assert_eq!(belief_line(&series, 0, &time).len(), series.len() - 1);
        assert_eq!(belief_line(&series, 12, &time).len(), series.len() - 1);
        let dir = tempfile::tempdir().unwrap();
        draw_beliefs(&report, &Taxonomy::embedded(), &dir.path().join("b.png")).unwrap();
        // A mission shorter than a second still gets a 1 s axis.
        assert_eq!(time_axis_s(std::iter::empty(), 0.0), 0.0..1.0);
    }

    #[test]
    fn plots_are_written() {
        let dir = tempfile::tempdir().unwrap();
        let report = synthetic_report();
        let taxonomy = Taxonomy::embedded();
        draw_beliefs(&report, &taxonomy, &dir.path().join("beliefs.png")).unwrap();
        draw_target(&report, &dir.path().join("target.png")).unwrap();
        for f in ["beliefs.png", "target.png"] {
            let bytes = std::fs::read(dir.path().join(f)).unwrap();
            assert_eq!(&bytes[1..4], b"PNG", "{f} is a PNG");
            assert!(bytes.len() > 5_000, "{f} has content");
        }
    }
}
