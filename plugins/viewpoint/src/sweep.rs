//! The pan sweep of a look-around: while the planner dwells to look around a room, the
//! camera pans to the nearer end of its range, then across to the other end, so the
//! look-around shows all of the room around the chair (what the planner's gain assumed),
//! not only the views the next-best-view scores highest at first (a long hall ahead
//! out-scores the key dish behind).

/// A pan is at a sweep end when within this, radians.
const AT_END_RAD: f32 = 0.05;

/// One look-around's sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PanSweep {
    /// Which dwell it belongs to (the action's start time, mission seconds).
    pub key: f64,
    /// The two ends, nearer first, radians.
    pub ends: [f32; 2],
    /// Ends reached so far.
    pub reached: usize,
}

impl PanSweep {
    /// How far a sweep needs to pan to see all around: until the image's edge reaches
    /// straight behind (π less half the horizontal field of view), within the range.
    pub fn reach_rad(pan_max: f32, horizontal_fov_rad: f32) -> f32 {
        pan_max
            .min(std::f32::consts::PI - 0.5 * horizontal_fov_rad)
            .max(0.0)
    }

    /// A sweep across `-pan_max..=pan_max` from `current_pan`, nearer end first.
    pub fn new(key: f64, current_pan: f32, pan_max: f32) -> Self {
        let first = if current_pan >= 0.0 {
            pan_max
        } else {
            -pan_max
        };
        Self {
            key,
            ends: [first, -first],
            reached: 0,
        }
    }

    /// The pan to ask for now, or `None` once both ends were reached.
    pub fn request(&mut self, current_pan: f32) -> Option<f32> {
        while self.reached < 2 && (current_pan - self.ends[self.reached]).abs() <= AT_END_RAD {
            self.reached += 1;
        }
        self.ends.get(self.reached).copied()
    }

    /// Seconds a whole sweep takes from `current_pan` at `slew_rps`.
    pub fn duration_s(current_pan: f32, pan_max: f32, slew_rps: f32) -> f32 {
        ((pan_max - current_pan.abs()) + 2.0 * pan_max) / slew_rps.max(1e-3)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweeps_to_the_nearer_end_then_across() {
        let mut s = PanSweep::new(1.0, -0.4, 2.6);
        assert_eq!(s.request(-0.4), Some(-2.6));
        assert_eq!(s.request(-1.5), Some(-2.6));
        assert_eq!(s.request(-2.58), Some(2.6));
        assert_eq!(s.request(0.0), Some(2.6));
        assert_eq!(s.request(2.6), None);
        assert_eq!(s.request(0.0), None, "done stays done");
        let mut right = PanSweep::new(2.0, 0.3, 2.6);
        assert_eq!(right.request(0.3), Some(2.6));
        // From the middle: 2.6 to the end, 5.2 across, at 1.5 rad/s.
        assert!((PanSweep::duration_s(0.0, 2.6, 1.5) - 7.8 / 1.5).abs() < 1e-5);
        // A 1.9 rad field of view sees straight behind at 2.19 rad of pan.
        assert!((PanSweep::reach_rad(2.6, 1.9) - (std::f32::consts::PI - 0.95)).abs() < 1e-6);
        assert_eq!(PanSweep::reach_rad(1.0, 1.9), 1.0);
    }
}
