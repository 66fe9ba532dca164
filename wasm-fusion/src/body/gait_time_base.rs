//! The time base of a gait recording as it was sampled: wireless modules drop packets, so time
//! stamps have gaps (most real recordings have some of 1–10 samples). The analysis needs evenly
//! spaced samples (its low-pass filters and lobe integrals), so each gap is filled with samples
//! interpolated linearly between its two ends at the nominal step; every recorded sample keeps its
//! own time and value. Gaps up to `MAX_BRIDGED_GAP_S` are bridged that way (a swing lasts 0.35 s
//! or more, so its lobe survives); longer ones are filled too, for the filters' sake, but nothing
//! measured across them is reported (the strides spanning one are dropped and counted). A sample
//! that repeats the previous time stamp (a counter glitch) is left out and counted; time going
//! backwards is an error.

use nalgebra::Vector3;

use crate::filters::SampleSeries;

/// A step longer than this many nominal steps is a gap.
const GAP_STEPS: f64 = 1.5;
/// The longest gap bridged by interpolation, s.
pub const MAX_BRIDGED_GAP_S: f64 = 0.15;

/// One gap: between the recorded samples at `from_s` and `to_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeGap {
    pub from_s: f64,
    pub to_s: f64,
    /// Nominal samples missing in it.
    pub missing_samples: usize,
    pub bridged: bool,
}

/// The recording on an even time base.
#[derive(Clone, Debug)]
pub struct EvenSamples {
    /// Nominal rate (1 / median step of the recorded samples), Hz, and step, s.
    pub rate_hz: f64,
    pub dt_s: f64,
    pub t_s: Vec<f64>,
    pub acc_m_s2: Vec<[f64; 3]>,
    pub gyr_rad_s: Vec<[f64; 3]>,
    /// Index of each recorded sample (those kept) in `t_s`.
    pub recorded_index: Vec<usize>,
    pub gaps: Vec<TimeGap>,
    /// Samples left out because they repeated the previous time stamp.
    pub repeated_time_stamps: usize,
}

impl EvenSamples {
    /// Whether the interval `from_s..to_s` overlaps a gap too long to bridge.
    pub fn crosses_unbridged_gap(&self, from_s: f64, to_s: f64) -> bool {
        self.gaps.iter().any(|g| !g.bridged && g.to_s > from_s && g.from_s < to_s)
    }

    /// The series as f32 arrays (what the orientation filters take).
    pub fn flat_f32(&self) -> (Vec<f32>, Vec<f32>) {
        let flat = |v: &[[f64; 3]]| v.iter().flat_map(|x| x.map(|c| c as f32)).collect();
        (flat(&self.acc_m_s2), flat(&self.gyr_rad_s))
    }
}

fn lerp(a: [f64; 3], b: [f64; 3], u: f64) -> [f64; 3] {
    (Vector3::from(a) + (Vector3::from(b) - Vector3::from(a)) * u).into()
}

/// Check the time stamps and put the samples on an even time base, or say what is wrong.
pub fn even_samples(series: &SampleSeries) -> Result<EvenSamples, String> {
    let t = series.t_s;
    if t.len() < 2 {
        return Err(format!("too short: {} samples", t.len()));
    }
    let mut kept = vec![0usize];
    let mut repeated = 0;
    for i in 1..t.len() {
        let last = t[*kept.last().unwrap()];
        match t[i].partial_cmp(&last) {
            Some(std::cmp::Ordering::Greater) => kept.push(i),
            Some(std::cmp::Ordering::Equal) => repeated += 1,
            _ => return Err(format!("time does not increase at sample {i} ({} s after {} s)", t[i], last)),
        }
    }
    let mut steps: Vec<f64> = kept.windows(2).map(|w| t[w[1]] - t[w[0]]).collect();
    if steps.is_empty() {
        return Err("too short: every sample has the same time stamp".into());
    }
    steps.sort_by(f64::total_cmp);
    let dt_s = steps[steps.len() / 2];
    let rate_hz = 1.0 / dt_s;
    let vec3 = |flat: &[f32], i: usize| [flat[3 * i] as f64, flat[3 * i + 1] as f64, flat[3 * i + 2] as f64];
    let mut out = EvenSamples {
        rate_hz,
        dt_s,
        t_s: Vec::with_capacity(kept.len()),
        acc_m_s2: Vec::with_capacity(kept.len()),
        gyr_rad_s: Vec::with_capacity(kept.len()),
        recorded_index: Vec::with_capacity(kept.len()),
        gaps: Vec::new(),
        repeated_time_stamps: repeated,
    };
    for (k, &i) in kept.iter().enumerate() {
        if k > 0 {
            let j = kept[k - 1];
            let step = t[i] - t[j];
            if step > GAP_STEPS * dt_s {
                let fill = (step / dt_s).round() as usize - 1;
                out.gaps.push(TimeGap {
                    from_s: t[j],
                    to_s: t[i],
                    missing_samples: fill.max(1),
                    bridged: step - dt_s <= MAX_BRIDGED_GAP_S + 1e-9,
                });
                for m in 1..=fill {
                    let u = m as f64 / (fill + 1) as f64;
                    out.t_s.push(t[j] + u * step);
                    out.acc_m_s2.push(lerp(vec3(series.acc_m_s2, j), vec3(series.acc_m_s2, i), u));
                    out.gyr_rad_s.push(lerp(vec3(series.gyr_rad_s, j), vec3(series.gyr_rad_s, i), u));
                }
            }
        }
        out.recorded_index.push(out.t_s.len());
        out.t_s.push(t[i]);
        out.acc_m_s2.push(vec3(series.acc_m_s2, i));
        out.gyr_rad_s.push(vec3(series.gyr_rad_s, i));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_are_filled_counted_and_judged_and_repeats_left_out() {
        let dt = 0.01;
        // 100 Hz with a 3-sample gap after 0.10 s, a repeated stamp at 0.20 s and a 0.5 s gap.
        let mut t: Vec<f64> = (0..=10).map(|i| i as f64 * dt).collect();
        t.extend((14..=20).map(|i| i as f64 * dt));
        t.push(0.20);
        t.extend((70..=80).map(|i| i as f64 * dt));
        let n = t.len();
        let acc: Vec<f32> = t.iter().flat_map(|&x| [x as f32, 0.0, 9.81]).collect();
        let gyr = vec![0.0f32; 3 * n];
        let even = even_samples(&SampleSeries::new(&t, &acc, &gyr, &[]).unwrap()).unwrap();
        assert!((even.rate_hz - 100.0).abs() < 1e-6);
        assert_eq!(even.repeated_time_stamps, 1);
        assert_eq!(even.gaps.len(), 2);
        assert_eq!((even.gaps[0].missing_samples, even.gaps[0].bridged), (3, true));
        assert_eq!((even.gaps[1].missing_samples, even.gaps[1].bridged), (49, false));
        // Evenly spaced now, and the filled values lie on the line between the gap's ends.
        assert!(even.t_s.windows(2).all(|w| ((w[1] - w[0]) - dt).abs() < 1e-9));
        assert!(even.t_s.iter().zip(&even.acc_m_s2).all(|(t, a)| (a[0] - t).abs() < 1e-6));
        assert_eq!(even.recorded_index.len(), n - 1);
        assert!(even.crosses_unbridged_gap(0.5, 0.6) && !even.crosses_unbridged_gap(0.05, 0.19));
        let back = [0.0, 0.01, 0.005];
        let z = vec![0.0f32; 9];
        let err = even_samples(&SampleSeries::new(&back, &z, &z, &[]).unwrap()).unwrap_err();
        assert!(err.contains("does not increase at sample 2"), "{err}");
    }
}
