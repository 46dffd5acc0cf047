//! The batch figures beyond the mean: time-SPL, percentiles of the time to find and the
//! cumulative share found over mission time. Pure functions over episode results, so
//! that a single run and merged shards compute them the same way.
//!
//! - **Time-SPL** of one episode is SPL with time in place of path:
//!   S · t* / max(t, t*), where S is success, t the mission time taken and t* the
//!   shortest time to a target viewpoint: the shortest path (SPL's l) driven at the
//!   chair's top cruise speed, the route follower's `cruise_mps` capped by the safety
//!   governor's `max_linear_mps` (0.7 m/s by default). No turn, look or stop is counted
//!   in t*, so even a perfect search scores below 1.
//! - **Percentiles** of the time to find are over the *found* episodes only, linearly
//!   interpolated between the closest ranks (numpy's default, Hyndman and Fan's type 7).
//!   A planner that finds fewer can score a lower p90; read it beside the success rate,
//!   or on the cumulative curve, whose denominator is every valid episode.

use crate::episode::EpisodeResult;

/// Time-SPL of one episode: S · t* / max(t, t*); 1 for a success whose shortest time is
/// 0 (it starts in view), 0 for a failure.
pub fn time_spl_term(success: bool, shortest_time_s: f64, time_s: f64) -> f64 {
    if !success {
        return 0.0;
    }
    // Zero, or NaN from a degenerate path: the target was in view from the start.
    if shortest_time_s.is_nan() || shortest_time_s <= 0.0 {
        return 1.0;
    }
    shortest_time_s / time_s.max(shortest_time_s)
}

/// The shortest time to a viewpoint: `shortest_path_m` at `cruise_mps`, both as the
/// episode's navigation layer and governor keep them.
pub fn shortest_time_s(shortest_path_m: f64, cruise_mps: f64, governor_max_mps: f64) -> f64 {
    let top = cruise_mps.min(governor_max_mps);
    if top > 0.0 {
        shortest_path_m / top
    } else {
        f64::INFINITY
    }
}

/// The `q`-th quantile (0..=1) of `values`, linearly interpolated between the closest
/// ranks; NaN when there are none.
pub fn quantile(values: &[f64], q: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let h = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// The mission times of the valid episodes that found the target.
pub fn found_times_s(results: &[EpisodeResult]) -> Vec<f64> {
    results
        .iter()
        .filter(|r| r.valid && r.success)
        .map(|r| r.time_s)
        .collect()
}

/// The cumulative share of valid episodes found by each mission time, as the corners of
/// a step line from (0, 0) to (`end_s`, success rate); every point lies within
/// [0, `end_s`] × [0, 1] (a find after `end_s` is drawn at `end_s`).
pub fn found_share_steps(results: &[EpisodeResult], end_s: f64) -> Vec<(f64, f64)> {
    let valid = results.iter().filter(|r| r.valid).count();
    let mut times = found_times_s(results);
    times.sort_by(f64::total_cmp);
    let mut points = vec![(0.0, 0.0)];
    if valid == 0 {
        points.push((end_s, 0.0));
        return points;
    }
    for (k, t) in times.iter().enumerate() {
        let t = t.clamp(0.0, end_s);
        points.push((t, k as f64 / valid as f64));
        points.push((t, (k + 1) as f64 / valid as f64));
    }
    points.push((end_s, times.len() as f64 / valid as f64));
    points
}

/// `a / b`, NaN when `b` is 0 (a ratio against a baseline that scored nothing).
pub fn ratio(a: f64, b: f64) -> f64 {
    if b.abs() > 1e-12 { a / b } else { f64::NAN }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn episode(seed: u64, success: bool, time_s: f64, valid: bool) -> EpisodeResult {
        let r = EpisodeResult {
            success,
            time_s,
            ..EpisodeResult::failed(seed, String::new(), 0.0)
        };
        if valid {
            EpisodeResult { error: None, ..r }
        } else {
            EpisodeResult::invalid(seed, "no pose".into(), 0.0)
        }
    }

    #[test]
    fn time_spl_is_spl_with_time() {
        assert_eq!(time_spl_term(false, 5.0, 5.0), 0.0);
        assert_eq!(time_spl_term(true, 5.0, 20.0), 0.25);
        // Faster than the bound (it cannot be, but rounding): capped at 1.
        assert_eq!(time_spl_term(true, 5.0, 4.0), 1.0);
        assert_eq!(time_spl_term(true, 0.0, 4.0), 1.0);
        assert_eq!(shortest_time_s(7.0, 0.7, 0.8), 10.0);
        assert_eq!(shortest_time_s(8.0, 0.9, 0.8), 10.0);
    }

    #[test]
    fn quantiles_interpolate_between_ranks() {
        assert!(quantile(&[], 0.5).is_nan());
        assert_eq!(quantile(&[3.0], 0.9), 3.0);
        assert_eq!(quantile(&[4.0, 1.0, 3.0, 2.0], 0.5), 2.5);
        // numpy.percentile([1, 2, 3, 4, 10], 90) = 7.6
        let p90 = quantile(&[10.0, 1.0, 2.0, 3.0, 4.0], 0.9);
        assert!((p90 - 7.6).abs() < 1e-12, "{p90}");
        assert_eq!(quantile(&[1.0, 2.0], 1.0), 2.0);
    }

    #[test]
    fn the_share_found_counts_every_valid_episode_and_stays_in_bounds() {
        let results = vec![
            episode(1, true, 30.0, true),
            episode(2, false, 300.0, true),
            episode(3, true, 10.0, true),
            episode(4, true, 50.0, false),
            episode(5, true, 400.0, true),
        ];
        assert_eq!(found_times_s(&results), vec![30.0, 10.0, 400.0]);
        let steps = found_share_steps(&results, 300.0);
        assert_eq!(steps.first(), Some(&(0.0, 0.0)));
        assert_eq!(steps[1..3], [(10.0, 0.0), (10.0, 0.25)]);
        assert_eq!(steps.last(), Some(&(300.0, 0.75)));
        assert!(
            steps
                .iter()
                .all(|&(t, s)| (0.0..=300.0).contains(&t) && (0.0..=1.0).contains(&s))
        );
        assert_eq!(found_share_steps(&[], 60.0), vec![(0.0, 0.0), (60.0, 0.0)]);
    }
}
