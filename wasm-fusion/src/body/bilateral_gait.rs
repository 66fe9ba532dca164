//! Left and right together, when both feet carry a module (one time base): steps alternating
//! between the feet, step times, double support, and the left/right asymmetry.

use super::gait_analysis::Stride;
use crate::json::Json;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Foot {
    Left,
    Right,
}

impl Foot {
    pub fn name(self) -> &'static str {
        match self {
            Foot::Left => "left",
            Foot::Right => "right",
        }
    }
}

/// A heel strike and the time since the other foot's heel strike before it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    pub foot: Foot,
    pub heel_strike_s: f64,
    pub step_time_s: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct BilateralGait {
    pub steps: Vec<Step>,
    /// Mean step time of each foot (the step that ends with its heel strike), s.
    pub mean_step_time_s: [f64; 2],
    /// |left − right| / mean of the two, %.
    pub step_time_asymmetry_pct: f64,
    /// Mean share of each foot's strides with both feet on the ground, %.
    pub double_support_pct: [f64; 2],
}

/// Steps longer than this are not steps of one walk (a pause), s.
const MAX_STEP_S: f64 = 1.5;

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Double support of one stride of `this` foot: from its heel strike to the other foot's toe
/// off, and from the other foot's heel strike to its own toe off.
fn double_support_pct(this: &Stride, other: &[Stride]) -> Option<f64> {
    let other_to = other.iter().map(|s| s.toe_off_s).find(|&t| t > this.heel_strike_s && t < this.toe_off_s)?;
    let other_hs = other.iter().map(|s| s.heel_strike_s).find(|&t| t > other_to && t < this.toe_off_s)?;
    Some(100.0 * ((other_to - this.heel_strike_s) + (this.toe_off_s - other_hs)) / this.stride_time_s)
}

pub fn combine_feet(left: &[Stride], right: &[Stride]) -> BilateralGait {
    let mut strikes: Vec<(f64, Foot)> = Vec::new();
    for (strides, foot) in [(left, Foot::Left), (right, Foot::Right)] {
        for s in strides {
            strikes.push((s.heel_strike_s, foot));
            strikes.push((s.next_heel_strike_s, foot));
        }
    }
    strikes.sort_by(|a, b| a.0.total_cmp(&b.0));
    strikes.dedup_by(|a, b| a.1 == b.1 && (a.0 - b.0).abs() < 1e-9);
    let steps: Vec<Step> = strikes
        .windows(2)
        .filter(|w| w[0].1 != w[1].1 && w[1].0 - w[0].0 <= MAX_STEP_S)
        .map(|w| Step { foot: w[1].1, heel_strike_s: w[1].0, step_time_s: w[1].0 - w[0].0 })
        .collect();
    let step_mean =
        |foot: Foot| mean(&steps.iter().filter(|s| s.foot == foot).map(|s| s.step_time_s).collect::<Vec<_>>());
    let mean_step_time_s = [step_mean(Foot::Left), step_mean(Foot::Right)];
    let ds = |this: &[Stride], other: &[Stride]| {
        mean(&this.iter().filter_map(|s| double_support_pct(s, other)).collect::<Vec<_>>())
    };
    BilateralGait {
        step_time_asymmetry_pct: 100.0 * (mean_step_time_s[0] - mean_step_time_s[1]).abs()
            / (0.5 * (mean_step_time_s[0] + mean_step_time_s[1])),
        mean_step_time_s,
        double_support_pct: [ds(left, right), ds(right, left)],
        steps,
    }
}

impl BilateralGait {
    pub fn to_json(&self) -> Json {
        Json::Obj(vec![
            (
                "steps".into(),
                Json::Arr(
                    self.steps
                        .iter()
                        .map(|s| {
                            Json::Obj(vec![
                                ("foot".into(), Json::Str(s.foot.name().into())),
                                ("heel_strike_s".into(), Json::Num(s.heel_strike_s)),
                                ("step_time_s".into(), Json::Num(s.step_time_s)),
                            ])
                        })
                        .collect(),
                ),
            ),
            (
                "mean_step_time_s".into(),
                Json::Obj(vec![
                    ("left".into(), Json::Num(self.mean_step_time_s[0])),
                    ("right".into(), Json::Num(self.mean_step_time_s[1])),
                ]),
            ),
            ("step_time_asymmetry_pct".into(), Json::Num(self.step_time_asymmetry_pct)),
            (
                "double_support_pct".into(),
                Json::Obj(vec![
                    ("left".into(), Json::Num(self.double_support_pct[0])),
                    ("right".into(), Json::Num(self.double_support_pct[1])),
                ]),
            ),
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strides(first_hs: f64, stride_s: f64, stance: f64, n: usize) -> Vec<Stride> {
        (0..n)
            .map(|k| {
                let hs = first_hs + k as f64 * stride_s;
                Stride {
                    heel_strike_s: hs,
                    foot_flat_s: None,
                    heel_off_s: None,
                    toe_off_s: hs + stance * stride_s,
                    next_heel_strike_s: hs + stride_s,
                    stride_time_s: stride_s,
                    cadence_steps_min: 120.0 / stride_s,
                    stance_pct: 100.0 * stance,
                    swing_pct: 100.0 * (1.0 - stance),
                    pitch_heel_strike_deg: 20.0,
                    pitch_toe_off_deg: -60.0,
                    heel_strike_from_impact: true,
                    stride_length_m: None,
                    speed_m_s: None,
                    max_height_m: None,
                    heading_change_deg: 0.0,
                    turn: false,
                    first: k == 0,
                    last: k + 1 == n,
                }
            })
            .collect()
    }

    #[test]
    fn symmetric_walking_alternates_with_20_percent_double_support() {
        // Stance 60 %: each foot's stride has two double-support phases of 10 %.
        let left = strides(1.0, 1.0, 0.6, 10);
        let right = strides(1.5, 1.0, 0.6, 10);
        let b = combine_feet(&left, &right);
        assert_eq!(b.steps.len(), 21, "11 heel strikes of each foot alternate");
        assert!(b.steps.windows(2).all(|w| w[0].foot != w[1].foot));
        assert!(b.steps.iter().all(|s| (s.step_time_s - 0.5).abs() < 1e-9));
        assert!(b.step_time_asymmetry_pct.abs() < 1e-9);
        assert!(
            (b.double_support_pct[0] - 20.0).abs() < 1e-9 && (b.double_support_pct[1] - 20.0).abs() < 1e-9,
            "{:?}",
            b.double_support_pct
        );
    }

    #[test]
    fn a_limp_shows_as_asymmetry() {
        // The right heel strikes 0.6 s after the left, the left 0.4 s after the right.
        let b = combine_feet(&strides(1.0, 1.0, 0.6, 10), &strides(1.6, 1.0, 0.6, 10));
        assert!(
            (b.mean_step_time_s[0] - 0.4).abs() < 1e-9 && (b.mean_step_time_s[1] - 0.6).abs() < 1e-9,
            "{:?}",
            b.mean_step_time_s
        );
        assert!((b.step_time_asymmetry_pct - 40.0).abs() < 1e-6);
    }
}
