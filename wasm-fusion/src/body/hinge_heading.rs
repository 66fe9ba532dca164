//! The heading offset between the earth frames of two adjacent modules, from the hinge
//! constraint of the joint between them: D. Laidig, T. Schauer, T. Seel, "Exploiting kinematic
//! constraints to compensate magnetic disturbances when calculating joint angles of approximate
//! hinge joints from orientation estimates of inertial sensors", ICORR 2017 (the 1-DoF
//! constraint; Laidig et al., EMBC 2019, extend it to 2-DoF joints).
//!
//! Each module's filter gives its orientation in an earth frame whose vertical is right (from
//! gravity) but whose heading may be its own: 6D fusion starts each module at its own heading
//! and lets it drift; 9D fusion follows the local field, which indoors turns from place to
//! place. The joint axis is one axis of both segments: `j_p` in the proximal sensor frame and
//! `j_d` in the distal one (`joint_axis`), so in a common frame `q_p ⊗ j_p = q_d ⊗ j_d`. With the
//! distal module's frame turned by `δ` about the vertical, `a = R_z(δ) b` with `a = q_p ⊗ j_p`
//! and `b = q_d ⊗ j_d` in their own frames. Per sample the horizontal parts give
//! `s = (b × a)·z`, `c = b_h · a_h`; their sums over a window give `δ = atan2(Σs, Σc)`, each
//! sample weighted by `|a_h| |b_h|` (a vertical axis says nothing about the heading). The knee's
//! axial rotation and ab/adduction (an approximate hinge) move `δ` back and forth about the
//! true offset: the window averages them out. `rating = |(Σs, Σc)| / n` is the mean weight
//! when the samples agree (1 for a horizontal axis), less when they disagree or the axis
//! stood near vertical; below `min_rating` the offset is held (offline: interpolated) rather
//! than estimated.
//!
//! Offline ([`heading_offsets`]): a centred window (no lag). Online ([`OnlineHingeHeading`]):
//! exponential sums with the same effective width, causal, for the live limb. One core
//! ([`constraint_terms`]) for both.

use nalgebra::Vector3;

use super::centred_window::centred_windows;
use crate::orientation::Orientation;

/// Settings of the heading estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HingeHeadingSettings {
    /// Width of the averaging window, s (online: twice the time constant of the sums).
    pub window_s: f64,
    /// Least rating for an estimate (mean `|a_h| |b_h|` of agreeing samples, 0–1).
    pub min_rating: f64,
}

impl Default for HingeHeadingSettings {
    fn default() -> Self {
        Self { window_s: 8.0, min_rating: 0.25 }
    }
}

/// `(s, c)` of one sample: sine and cosine parts of the turn taking `b = q_d ⊗ j_d` onto
/// `a = q_p ⊗ j_p` about the vertical, each scaled by the two horizontal lengths.
pub fn constraint_terms(q_p: &Orientation, j_p: &Vector3<f64>, q_d: &Orientation, j_d: &Vector3<f64>) -> (f64, f64) {
    let a = q_p * j_p;
    let b = q_d * j_d;
    (b.x * a.y - b.y * a.x, b.x * a.x + b.y * a.y)
}

/// The turn about the vertical, rad, that takes the distal module's earth frame onto the
/// proximal one's (apply as `R_z(δ) ⊗ q_d`), per sample, with its rating (0–1). Samples are on
/// one time axis `t_s`; where the rating stays below `min_rating` the offset is interpolated
/// between the nearest estimates (held before the first and after the last); with none at all
/// the result is `None`.
pub fn heading_offsets(
    t_s: &[f64],
    proximal: &[Orientation],
    distal: &[Orientation],
    j_p: &Vector3<f64>,
    j_d: &Vector3<f64>,
    settings: &HingeHeadingSettings,
) -> Option<(Vec<f64>, Vec<f64>)> {
    let n = t_s.len().min(proximal.len()).min(distal.len());
    let mut cum = vec![(0.0, 0.0); n + 1];
    for i in 0..n {
        let (s, c) = constraint_terms(&proximal[i], j_p, &distal[i], j_d);
        cum[i + 1] = (cum[i].0 + s, cum[i].1 + c);
    }
    let mut delta = vec![f64::NAN; n];
    let mut rating = vec![0.0; n];
    for (i, w) in centred_windows(&t_s[..n], 0.5 * settings.window_s) {
        let (s, c) = (cum[w.end].0 - cum[w.start].0, cum[w.end].1 - cum[w.start].1);
        rating[i] = s.hypot(c) / w.len() as f64;
        if rating[i] >= settings.min_rating {
            delta[i] = s.atan2(c);
        }
    }
    fill_gaps(&mut delta).then_some((delta, rating))
}

/// Unwrap the estimates and interpolate across the gaps (NaN); false when all are gaps.
pub(super) fn fill_gaps(delta: &mut [f64]) -> bool {
    let known: Vec<usize> = (0..delta.len()).filter(|&i| delta[i].is_finite()).collect();
    let Some(&first) = known.first() else { return false };
    // Unwrap along the known samples so interpolation never crosses ±π the long way.
    for w in known.windows(2) {
        let (a, b) = (delta[w[0]], delta[w[1]]);
        delta[w[1]] = a + wrap_pi(b - a);
    }
    for i in 0..first {
        delta[i] = delta[first];
    }
    for w in known.windows(2) {
        let (a, b) = (w[0], w[1]);
        for i in a + 1..b {
            let u = (i - a) as f64 / (b - a) as f64;
            delta[i] = delta[a] + u * (delta[b] - delta[a]);
        }
    }
    let last = *known.last().unwrap();
    for i in last + 1..delta.len() {
        delta[i] = delta[last];
    }
    true
}

pub use crate::orientation::wrap_pi;

/// The causal counterpart of [`heading_offsets`] for streamed samples: exponentially weighted
/// sums with time constant `window_s / 2`.
#[derive(Clone, Copy, Debug)]
pub struct OnlineHingeHeading {
    settings: HingeHeadingSettings,
    j_p: Vector3<f64>,
    j_d: Vector3<f64>,
    sum: (f64, f64),
    /// Sum of the weights (the number of samples, exponentially weighted).
    count: f64,
    /// The last estimate, rad (held while the rating is low); `None` before the first.
    delta: Option<f64>,
    rating: f64,
}

impl OnlineHingeHeading {
    /// Start from `initial_rad` (e.g. the offline estimate at the end of the alignment), or from
    /// nothing.
    pub fn new(j_p: Vector3<f64>, j_d: Vector3<f64>, settings: HingeHeadingSettings, initial_rad: Option<f64>) -> Self {
        Self { settings, j_p, j_d, sum: (0.0, 0.0), count: 0.0, delta: initial_rad, rating: 0.0 }
    }

    /// The offset last estimated, rad (`None` before the first).
    pub fn offset_rad(&self) -> Option<f64> {
        self.delta
    }

    /// Add one sample `dt_s` after the previous one; returns the offset, rad, if known.
    pub fn update(&mut self, dt_s: f64, q_p: &Orientation, q_d: &Orientation) -> Option<f64> {
        let tau = 0.5 * self.settings.window_s;
        let keep = (-dt_s.max(0.0) / tau).exp();
        let (s, c) = constraint_terms(q_p, &self.j_p, q_d, &self.j_d);
        self.sum = (self.sum.0 * keep + s, self.sum.1 * keep + c);
        self.count = self.count * keep + 1.0;
        self.rating = self.sum.0.hypot(self.sum.1) / self.count;
        if self.rating >= self.settings.min_rating {
            self.delta = Some(self.sum.0.atan2(self.sum.1));
        }
        self.delta
    }

    pub fn rating(&self) -> f64 {
        self.rating
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Unit, UnitQuaternion};

    fn yaw(a: f64) -> Orientation {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a)
    }

    /// A knee flexing while the thigh swings; the shank's frame turned by a drifting offset:
    /// the offset is found from the orientations alone, offline and online.
    #[test]
    fn drifting_offset_of_a_swinging_hinge() {
        let j_p = Vector3::new(0.2, 0.9, -0.3).normalize();
        let mount_d = UnitQuaternion::from_euler_angles(0.4, -1.1, 2.0);
        let j_d = mount_d.inverse() * j_p; // the same physical axis in the distal frame (at zero flexion)
        let t: Vec<f64> = (0..6000).map(|i| i as f64 * 0.01).collect();
        let true_offset = |t: f64| 0.3 + 0.01 * t; // rad, drifting 0.6°/s
        let (mut p, mut d) = (Vec::new(), Vec::new());
        for &ti in &t {
            let qp = yaw(0.5 * (0.2 * ti).sin())
                * UnitQuaternion::from_axis_angle(&Unit::new_normalize(Vector3::new(1.0, 0.0, 0.3)), 0.4 * ti.sin());
            let flex = UnitQuaternion::from_axis_angle(&Unit::new_normalize(j_p), 0.8 * (1.0 - (2.0 * ti).cos()));
            let qd_common = qp * flex * mount_d;
            p.push(qp);
            d.push(yaw(-true_offset(ti)) * qd_common);
        }
        let (delta, rating) = heading_offsets(&t, &p, &d, &j_p, &j_d, &HingeHeadingSettings::default()).unwrap();
        let mut online = OnlineHingeHeading::new(j_p, j_d, HingeHeadingSettings::default(), None);
        for i in 0..t.len() {
            // Within half a window of the ends the window is one-sided: the drift then shows.
            let e = wrap_pi(delta[i] - true_offset(t[i]));
            // Inside, the samples' weights (|a_h| |b_h|, varying as the thigh swings) move the
            // window's weighted centre by up to ~0.2 s, so the drift (0.01 rad/s) shows by ~2e-3.
            let tol = if t[i] < 4.0 || t[i] > 55.99 - 4.0 { 0.01 * 4.0 } else { 3e-3 };
            assert!(e.abs() < tol, "offline at {}: {e}", t[i]);
            assert!(rating[i] > 0.5);
            let o = online.update(0.01, &p[i], &d[i]).unwrap();
            if t[i] > 10.0 {
                // Lag of the exponential sums: drift rate × time constant.
                assert!(wrap_pi(o - true_offset(t[i])).abs() < 0.01 * 4.5, "online at {}: {o}", t[i]);
            }
        }
    }

    #[test]
    fn a_vertical_axis_gives_no_heading() {
        let t: Vec<f64> = (0..500).map(|i| i as f64 * 0.01).collect();
        let q = vec![Orientation::identity(); t.len()];
        let up = Vector3::z();
        assert!(heading_offsets(&t, &q, &q, &up, &up, &HingeHeadingSettings::default()).is_none());
    }
}
