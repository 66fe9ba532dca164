//! The flexion windows of a limb session found automatically: for each joint k, the stretch of
//! time in which joint k moved while the other two joints stayed (nearly) still, as the
//! alignment refinement ([`super::limb_session::LimbSession::refine_with_flexion`]) needs it.
//!
//! Joint k's motion is the angular rate of segment k relative to segment k − 1 (the trunk, still,
//! for k = 0: the module's own rate), from the two modules' orientations and gyroscopes
//! ([`super::sensor_alignment::relative_rate`]). Each joint's relative rate is smoothed to a
//! moving RMS over `smoothing_s` (longer than the pause at a flexion's turning point); joint k
//! counts as flexing alone where its RMS is at least `min_rate_rad_s` and each other joint's is
//! below `max_other_share` of it. Each run of such samples is trimmed to where joint k's own rate
//! reached `min_rate_rad_s` (the smoothing spreads half its width beyond the movement); of the
//! runs then lasting at least `min_duration_s`, the one that turned the joint furthest (∫ rate dt)
//! is joint k's window. When all joints move
//! together, none is alone, so free movement is not taken for a flexion.

use super::limb_session::ModuleSample;
use super::segment_chain::Limb;
use super::sensor_alignment::relative_rate;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlexionSearch {
    /// Search from this time on (the end of the reference pose), s.
    pub from_s: f64,
    /// Width of the moving RMS, s.
    pub smoothing_s: f64,
    /// Least RMS relative rate of the flexing joint, rad/s (what `hinge_axes` needs).
    pub min_rate_rad_s: f64,
    /// Largest RMS rate of every other joint, as a share of the flexing joint's.
    pub max_other_share: f64,
    /// Shortest window, s.
    pub min_duration_s: f64,
}

impl FlexionSearch {
    pub fn from(from_s: f64) -> Self {
        Self { from_s, smoothing_s: 1.0, min_rate_rad_s: 0.3, max_other_share: 0.25, min_duration_s: 1.0 }
    }
}

/// Moving RMS of `rate` over a centred window of `width_s` (samples at times `t_s`).
pub(crate) fn moving_rms(t_s: &[f64], rate: &[f64], width_s: f64) -> Vec<f64> {
    let mut sum_sq = vec![0.0; rate.len() + 1];
    for (i, r) in rate.iter().enumerate() {
        sum_sq[i + 1] = sum_sq[i] + r * r;
    }
    (0..rate.len())
        .map(|i| {
            let a = t_s.partition_point(|&t| t < t_s[i] - 0.5 * width_s);
            let b = t_s.partition_point(|&t| t <= t_s[i] + 0.5 * width_s);
            ((sum_sq[b] - sum_sq[a]) / (b - a) as f64).sqrt()
        })
        .collect()
}

/// The three windows `[from, to)`, s, joint order (proximal first), from the three modules'
/// samples on the time axis `t_s` (sensor-to-earth orientation in one earth frame, gyroscope).
/// Errors name the first joint whose lone flexion was not found.
pub fn find_flexion_windows(
    limb: Limb,
    t_s: &[f64],
    modules: [&[ModuleSample]; 3],
    search: &FlexionSearch,
) -> Result<[(f64, f64); 3], String> {
    let [a, b, c] = find_each_flexion_window(limb, t_s, modules, search)?;
    Ok([a?, b?, c?])
}

/// One joint's window `[from, to)`, s, or why it was not found (the joint named).
pub type JointWindow = Result<(f64, f64), String>;

/// Each joint's window `[from, to)`, s, or why it was not found (the joint named), on its own:
/// the live limb follows the joints as they are flexed one after the other. The outer error is
/// for input that does not fit.
pub fn find_each_flexion_window(
    limb: Limb,
    t_s: &[f64],
    modules: [&[ModuleSample]; 3],
    search: &FlexionSearch,
) -> Result<[JointWindow; 3], String> {
    let n = t_s.len();
    if modules.iter().any(|m| m.len() != n) {
        return Err("every module needs one sample per time".into());
    }
    let start = t_s.partition_point(|&t| t < search.from_s);
    let t = &t_s[start..];
    let rates: Vec<Vec<f64>> = (0..3)
        .map(|k| {
            (start..n)
                .map(|i| match k {
                    0 => nalgebra::Vector3::from(modules[0][i].1).norm(),
                    _ => relative_rate(&modules[k - 1][i], &modules[k][i]).norm(),
                })
                .collect()
        })
        .collect();
    let rms: Vec<Vec<f64>> = rates.iter().map(|r| moving_rms(t, r, search.smoothing_s)).collect();
    Ok(std::array::from_fn(|k| {
        let alone = |i: usize| {
            rms[k][i] >= search.min_rate_rad_s
                && (0..3).filter(|&j| j != k).all(|j| rms[j][i] < search.max_other_share * rms[k][i])
        };
        // (turn, from, to) of the best run so far.
        let mut best: Option<(f64, f64, f64)> = None;
        let mut i = 0;
        while i < t.len() {
            if !alone(i) {
                i += 1;
                continue;
            }
            let a = i;
            while i < t.len() && alone(i) {
                i += 1;
            }
            // The smoothing reaches half its width beyond the movement: trim the run to where
            // the joint itself turned at the least rate.
            let first = (a..i).find(|&j| rates[k][j] >= search.min_rate_rad_s).unwrap_or(a);
            let last = (a..i).rev().find(|&j| rates[k][j] >= search.min_rate_rad_s).unwrap_or(i - 1);
            let (from, to) = (t[first], t[(last + 1).min(t.len() - 1)]);
            let turn: f64 = (first..=last).map(|j| rates[k][j] * (t[(j + 1).min(t.len() - 1)] - t[j])).sum();
            if to - from >= search.min_duration_s && best.is_none_or(|b| turn > b.0) {
                best = Some((turn, from, to));
            }
        }
        let Some((_, from, to)) = best else {
            let joint = limb.joint_names()[k];
            return Err(format!(
                "no flexion of the {joint} alone found after {:.1} s: it must move for at least {} s (RMS ≥ {} rad/s) while the other joints stay still",
                search.from_s, search.min_duration_s, search.min_rate_rad_s
            ));
        };
        Ok((from, to))
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::segment_chain::Side;
    use crate::testkit::limb_accuracy::{limb_accuracy, AlignmentOptions, FlexionWindows};
    use crate::testkit::limb_simulation::{LimbSimSettings, Protocol};

    #[test]
    fn body_flexion_windows_found_and_as_good_as_typed_ones() {
        let wrong = 25f64.to_radians();
        for (limb, side, rate, seed) in [
            (Limb::Upper, Side::Right, 100.0, 31),
            (Limb::Lower, Side::Left, 100.0, 32),
            (Limb::Upper, Side::Left, 50.0, 33),
            (Limb::Lower, Side::Right, 200.0, 34),
        ] {
            let s = LimbSimSettings::new(limb, side, rate, seed);
            let truth = Protocol::new(s.movement_s, s.flexed_joints);
            let auto = limb_accuracy(
                &s,
                "robust",
                AlignmentOptions { flexions: FlexionWindows::Auto, facing_error_rad: wrong },
            )
            .unwrap();
            let typed = limb_accuracy(
                &s,
                "robust",
                AlignmentOptions { flexions: FlexionWindows::Typed, facing_error_rad: wrong },
            )
            .unwrap();
            let found = auto.flexion_windows_s.unwrap();
            println!(
                "{limb:?} {side:?} {rate} Hz: windows {found:?}; worst RMS auto {:.2}°, typed {:.2}°",
                auto.worst_rms_deg(),
                typed.worst_rms_deg()
            );
            for k in 0..3 {
                let ((a, b), (t0, t1)) = (found[k], truth.flexion_s[k]);
                // Most of the true window, nothing of the neighbours' or of the free movement.
                assert!(
                    b.min(t1) - a.max(t0) > 0.6 * (t1 - t0) && a > t0 - 0.15 && b < t1 + 0.15,
                    "joint {k}: found {a}–{b}, true {t0}–{t1}"
                );
            }
            assert!(auto.worst_rms_deg() < 2.0, "{:?}", auto.rms_deg);
            assert!(
                (auto.worst_rms_deg() - typed.worst_rms_deg()).abs() < 0.5,
                "auto {:?} typed {:?}",
                auto.rms_deg,
                typed.rms_deg
            );
        }
    }

    #[test]
    fn body_flexion_windows_missing_flexions_are_named() {
        let auto = AlignmentOptions { flexions: FlexionWindows::Auto, facing_error_rad: 0.0 };
        // No single-joint flexions at all: the first joint's is missing (the free movement moves
        // every joint together, so it does not count).
        let none =
            LimbSimSettings { flexed_joints: [false; 3], ..LimbSimSettings::new(Limb::Lower, Side::Right, 100.0, 41) };
        let e = limb_accuracy(&none, "robust", auto).unwrap_err();
        assert!(e.contains("no flexion of the hip alone"), "{e}");
        // The wrist left out.
        let two = LimbSimSettings {
            flexed_joints: [true, true, false],
            ..LimbSimSettings::new(Limb::Upper, Side::Left, 100.0, 42)
        };
        let e = limb_accuracy(&two, "robust", auto).unwrap_err();
        assert!(e.contains("no flexion of the wrist alone"), "{e}");
    }

    #[test]
    fn body_flexion_windows_each_joint_on_its_own() {
        // Joint 0 turns alone 1–3 s (every module rotating together: the others' relative rates
        // are zero), joint 2 alone 5–7 s (the distal module only); joint 1 never.
        let t: Vec<f64> = (0..1000).map(|i| i as f64 * 0.01).collect();
        let still = (crate::orientation::Orientation::identity(), [0.0; 3]);
        let turning = (crate::orientation::Orientation::identity(), [1.0, 0.0, 0.0]);
        let m = |moving: &dyn Fn(f64) -> bool| -> Vec<ModuleSample> {
            t.iter().map(|&x| if moving(x) { turning } else { still }).collect()
        };
        let (a, b, c) = (
            m(&|x| (1.0..3.0).contains(&x)),
            m(&|x| (1.0..3.0).contains(&x)),
            m(&|x| (1.0..3.0).contains(&x) || (5.0..7.0).contains(&x)),
        );
        let found = find_each_flexion_window(Limb::Upper, &t, [&a, &b, &c], &FlexionSearch::from(0.0)).unwrap();
        let (a0, b0) = found[0].clone().unwrap();
        let (a2, b2) = found[2].clone().unwrap();
        assert!((a0 - 1.0).abs() < 0.05 && (b0 - 3.0).abs() < 0.05, "{a0} {b0}");
        assert!((a2 - 5.0).abs() < 0.05 && (b2 - 7.0).abs() < 0.05, "{a2} {b2}");
        assert!(found[1].as_ref().unwrap_err().contains("elbow"), "{:?}", found[1]);
        assert!(find_flexion_windows(Limb::Upper, &t, [&a, &b, &c], &FlexionSearch::from(0.0))
            .unwrap_err()
            .contains("elbow"));
    }
}
