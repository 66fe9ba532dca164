//! CSV exports of a limb or gait session: joint angles per sample and gait events per stride.

use std::fmt::Write;

use super::gait_analysis::Stride;
use super::joint_angles::angle_names;
use super::segment_chain::Limb;

/// `t_s` and the nine clinical angles (`…_deg`), one row per sample.
pub fn joint_angles_csv(limb: Limb, t_s: &[f64], angles_deg: &[[f64; 9]]) -> String {
    let mut out = String::from("t_s");
    for name in angle_names(limb).iter().flatten() {
        let _ = write!(out, ",{name}_deg");
    }
    out.push('\n');
    for (t, a) in t_s.iter().zip(angles_deg) {
        let _ = write!(out, "{t:.6}");
        for v in a {
            let _ = write!(out, ",{v:.3}");
        }
        out.push('\n');
    }
    out
}

/// One row per stride; an absent foot flat or heel off is an empty field.
pub fn gait_events_csv(strides: &[Stride]) -> String {
    let mut out = String::from(
        "heel_strike_s,foot_flat_s,heel_off_s,toe_off_s,next_heel_strike_s,stride_time_s,cadence_steps_min,stance_pct,swing_pct,pitch_heel_strike_deg,pitch_toe_off_deg\n",
    );
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.4}"));
    for s in strides {
        let _ = writeln!(
            out,
            "{:.4},{},{},{:.4},{:.4},{:.4},{:.2},{:.2},{:.2},{:.2},{:.2}",
            s.heel_strike_s,
            opt(s.foot_flat_s),
            opt(s.heel_off_s),
            s.toe_off_s,
            s.next_heel_strike_s,
            s.stride_time_s,
            s.cadence_steps_min,
            s.stance_pct,
            s.swing_pct,
            s.pitch_heel_strike_deg,
            s.pitch_toe_off_deg
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_and_rows() {
        let csv = joint_angles_csv(Limb::Lower, &[0.0, 0.01], &[[1.0; 9], [2.0; 9]]);
        let lines: Vec<&str> = csv.lines().collect();
        assert!(lines[0].starts_with("t_s,hip_flexion_deg,hip_adduction_deg"));
        assert_eq!(lines[0].split(',').count(), 10);
        assert_eq!(lines[2], "0.010000,2.000,2.000,2.000,2.000,2.000,2.000,2.000,2.000,2.000");
    }
}
