//! Steps the foot's rotation does not show: found from the foot's horizontal displacement
//! between two still phases (a foot-mounted strapdown with zero-velocity updates, as for the
//! stride length: [`super::foot_trajectory`]).
//!
//! The swing detector ([`super::gait_events`]) rests on the toes-up lobe of the foot's sagittal
//! rate. A shuffled or slid step — the last one before a stop or a turn, the small steps that
//! square the feet after it — moves the foot with little or no toes-up turn, and no lobe shows
//! it (IPOL 2023: 93 of the 135 heel strikes the detector missed in straight walking). But the
//! foot still stood still before and after it, and moved between: integrating the accelerometer
//! from one still phase to the next, with the velocity set to zero at both ends, gives how far.
//!
//! Rules: still phases are runs of at least `min_still_s` where the 3-axis rate, averaged over
//! 50 ms, stays under `still_rate_rad_s`; between two of them `min_step_s` to `max_step_s` apart
//! with no detected heel strike from `swing_margin_s.0` before the second's start to
//! `swing_margin_s.1` after it (a detected stride's own stance begins 0.3–0.4 s after its heel
//! strike), a horizontal displacement of at least `min_step_m` is a step. Its heel strike is the
//! largest change of acceleration between two samples in the `hs_search_s` before the foot is
//! still again (the impact of contact); its toe off the fastest toes-down turn between the first
//! still phase's end and the middle of the step, else that end. The thresholds were chosen on
//! the odd-numbered subjects of IPOL 2023 and checked on the even ones (docs/body.md).

use nalgebra::Vector3;

use super::foot_trajectory::stride_trajectory;
use super::gait_events::SwingEvents;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisplacementStepSettings {
    pub still_rate_rad_s: f64,
    pub min_still_s: f64,
    pub min_step_s: f64,
    pub max_step_s: f64,
    pub min_step_m: f64,
    /// No step is added where a detected heel strike lies this long before (after) the foot is
    /// still again, s.
    pub swing_margin_s: (f64, f64),
    pub hs_search_s: f64,
}

impl Default for DisplacementStepSettings {
    fn default() -> Self {
        Self {
            still_rate_rad_s: 0.7,
            min_still_s: 0.1,
            min_step_s: 0.25,
            max_step_s: 2.0,
            min_step_m: 0.15,
            swing_margin_s: (0.8, 0.2),
            hs_search_s: 0.4,
        }
    }
}

/// Runs of at least `min_len` samples where `rate` is under `level`, as index ranges (also the
/// shank's standing phases in [`super::gait_analysis`]).
pub fn still_runs(rate: &[f64], level: f64, min_len: usize) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, &r) in rate.iter().chain(std::iter::once(&f64::INFINITY)).enumerate() {
        match (r < level, start) {
            (true, None) => start = Some(i),
            (false, Some(a)) => {
                if i - a >= min_len {
                    out.push(a..i);
                }
                start = None;
            }
            _ => {}
        }
    }
    out
}

/// The steps between still phases that no swing in `swings` accounts for, as swings
/// (`end_step`, `from_displacement`). `g_timing_rad_s` is the sagittal rate (toes up positive)
/// the detector times its events by; the samples are evenly spaced by `dt_s`.
pub fn displacement_steps(
    t_s: &[f64],
    acc_m_s2: &[[f64; 3]],
    gyr_rad_s: &[[f64; 3]],
    g_timing_rad_s: &[f64],
    dt_s: f64,
    swings: &[SwingEvents],
    s: &DisplacementStepSettings,
) -> Vec<SwingEvents> {
    let n = t_s.len();
    let w = ((0.05 / dt_s).round() as usize).max(1);
    let norm: Vec<f64> = gyr_rad_s.iter().map(|g| Vector3::from(*g).norm()).collect();
    // Centred moving average over `w` samples.
    let rate: Vec<f64> = (0..n)
        .map(|i| {
            let r = i.saturating_sub(w / 2)..(i + w - w / 2).min(n);
            norm[r.clone()].iter().sum::<f64>() / r.len() as f64
        })
        .collect();
    let runs = still_runs(&rate, s.still_rate_rad_s, (s.min_still_s / dt_s).ceil() as usize);
    let mut out = Vec::new();
    for pair in runs.windows(2) {
        let (from, to) = (pair[0].end - 1, pair[1].start);
        let step_s = t_s[to] - t_s[from];
        if !(s.min_step_s..=s.max_step_s).contains(&step_s) {
            continue;
        }
        let still_again_s = t_s[to];
        if swings
            .iter()
            .any(|w| (-s.swing_margin_s.0..=s.swing_margin_s.1).contains(&(w.heel_strike_s - still_again_s)))
        {
            continue;
        }
        // Any forward axis: only the horizontal length is used.
        let Some(trajectory) = stride_trajectory(acc_m_s2, gyr_rad_s, dt_s, from, to, &Vector3::x()) else {
            continue;
        };
        if trajectory.length_m < s.min_step_m {
            continue;
        }
        let search = (to.saturating_sub((s.hs_search_s / dt_s).round() as usize)).max(from + 1)..to + 1;
        let Some(contact) = search.max_by(|&a, &b| {
            let change = |i: usize| (Vector3::from(acc_m_s2[i]) - Vector3::from(acc_m_s2[i - 1])).norm();
            change(a).total_cmp(&change(b))
        }) else {
            continue;
        };
        let middle = (from + to) / 2;
        let toe_off_s = (from..middle.max(from + 1))
            .min_by(|&a, &b| g_timing_rad_s[a].total_cmp(&g_timing_rad_s[b]))
            .filter(|&i| g_timing_rad_s[i] < 0.0)
            .map_or(t_s[from], |i| t_s[i]);
        let turn_deg = g_timing_rad_s[from..to].iter().map(|g| g.max(0.0)).sum::<f64>() * dt_s;
        out.push(SwingEvents {
            toe_off_s,
            heel_strike_s: t_s[contact] - 0.5 * dt_s,
            impact: true,
            foot_flat_s: None,
            heel_off_s: None,
            lobe: (from, to),
            turn_deg: turn_deg.to_degrees(),
            end_step: true,
            from_displacement: true,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    /// 100 Hz: still, then the foot slid `len_m` along x in `dur_s` without turning, then still.
    fn slide(len_m: f64, dur_s: f64) -> (Vec<f64>, Vec<[f64; 3]>, Vec<[f64; 3]>) {
        let dt = 0.01;
        let pi = std::f64::consts::PI;
        let mount = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.3);
        let (mut t, mut acc, mut gyr) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..300 {
            let ts = i as f64 * dt;
            let u = ((ts - 1.0) / dur_s).clamp(0.0, 1.0);
            let moving = ts > 1.0 && ts < 1.0 + dur_s;
            let ax = if moving { len_m / (dur_s * dur_s) * 2.0 * pi * (2.0 * pi * u).sin() } else { 0.0 };
            // A little turn about the vertical while moving (a shuffle is not rotation-free: it
            // ends the still phase), and no toes-up lobe.
            let yaw_rate = if moving { 2.0 * (pi * u).sin() } else { 0.0 };
            let yaw = 2.0 * dur_s / pi * (1.0 - (pi * u).cos());
            let body = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * mount.inverse();
            let f = body.inverse() * Vector3::new(ax, 0.0, 9.81);
            let g = body.inverse() * Vector3::new(0.0, 0.0, yaw_rate);
            t.push(ts);
            acc.push([f.x, f.y, f.z]);
            gyr.push([g.x, g.y, g.z]);
        }
        (t, acc, gyr)
    }

    #[test]
    fn a_slid_step_without_a_toes_up_turn_is_found_and_a_sway_is_not() {
        let s = DisplacementStepSettings::default();
        let (t, acc, gyr) = slide(0.3, 0.6);
        let g_timing = vec![0.0; t.len()];
        let steps = displacement_steps(&t, &acc, &gyr, &g_timing, 0.01, &[], &s);
        assert_eq!(steps.len(), 1, "{steps:?}");
        let step = steps[0];
        assert!(step.from_displacement && step.end_step);
        // Contact: the foot is stopped at 1.6 s; the largest change of acceleration lies in the
        // step's last part.
        assert!((1.2..=1.61).contains(&step.heel_strike_s), "{step:?}");
        assert!(step.toe_off_s < step.heel_strike_s);
        // 5 cm: a weight shift, not a step.
        let (t, acc, gyr) = slide(0.05, 0.6);
        assert!(displacement_steps(&t, &acc, &gyr, &g_timing, 0.01, &[], &s).is_empty());
        // A step the swing detector found already is not found again.
        let (t, acc, gyr) = slide(0.3, 0.6);
        let detected = SwingEvents { heel_strike_s: 1.55, ..steps[0] };
        assert!(displacement_steps(&t, &acc, &gyr, &g_timing, 0.01, &[detected], &s).is_empty());
    }
}
