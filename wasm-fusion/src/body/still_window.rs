//! The static reference pose of a limb session found automatically: the first stretch in which
//! every module held still, as the alignment (`LimbSession::from_reference_pose`) needs it, and
//! how still each module was over a given stretch (to say which one moved).
//!
//! Each module's angular rate |ω| is smoothed to a moving RMS over `smoothing_s`; a sample counts
//! as still when every module's RMS is below `max_rate_rad_s` (the live limb's threshold, so a
//! recording and a live capture accept the same pose). The first run of still samples lasting at
//! least `min_duration_s` is the pose (the smoothing already keeps the run half its width inside
//! the still stretch: a movement raises the RMS that far ahead of and after it).

use super::flexion_windows::moving_rms;
use super::segment_chain::Limb;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StillSearch {
    /// Search from this time on (the filters' first samples are not settled), s.
    pub from_s: f64,
    /// Width of the moving RMS, s.
    pub smoothing_s: f64,
    /// Largest RMS angular rate of any module, rad/s.
    pub max_rate_rad_s: f64,
    /// Shortest pose, s.
    pub min_duration_s: f64,
}

impl StillSearch {
    pub fn from(from_s: f64) -> Self {
        Self { from_s, smoothing_s: 0.5, max_rate_rad_s: 0.15, min_duration_s: 2.0 }
    }
}

/// RMS angular rate of each module over `[from_s, to_s]`, rad/s (NaN where it has no sample).
pub fn still_rates_rad_s(t_s: &[f64], gyr_norm_rad_s: [&[f64]; 3], from_s: f64, to_s: f64) -> [f64; 3] {
    let a = t_s.partition_point(|&t| t < from_s);
    let b = t_s.partition_point(|&t| t <= to_s);
    gyr_norm_rad_s.map(|g| {
        let w = &g[a.min(g.len())..b.min(g.len())];
        (w.iter().map(|r| r * r).sum::<f64>() / w.len() as f64).sqrt()
    })
}

/// The first still stretch `[from, to]`, s, of three modules whose angular rates |ω| (rad/s) are
/// sampled at `t_s`. The error says which module moved most where it was stillest.
pub fn find_still_window(
    limb: Limb,
    t_s: &[f64],
    gyr_norm_rad_s: [&[f64]; 3],
    search: &StillSearch,
) -> Result<(f64, f64), String> {
    if gyr_norm_rad_s.iter().any(|g| g.len() != t_s.len()) {
        return Err("every module needs one angular rate per time".into());
    }
    let start = t_s.partition_point(|&t| t < search.from_s);
    let t = &t_s[start..];
    let rms: Vec<Vec<f64>> = gyr_norm_rad_s.iter().map(|g| moving_rms(t, &g[start..], search.smoothing_s)).collect();
    let still = |i: usize| rms.iter().all(|r| r[i] < search.max_rate_rad_s);
    let mut longest_s: f64 = 0.0;
    let mut i = 0;
    while i < t.len() {
        if !still(i) {
            i += 1;
            continue;
        }
        let a = i;
        while i < t.len() && still(i) {
            i += 1;
        }
        let (from, to) = (t[a], t[i - 1]);
        if to - from >= search.min_duration_s {
            return Ok((from, to));
        }
        longest_s = longest_s.max(to - from);
    }
    if longest_s > 0.0 {
        return Err(format!(
            "no still pose found after {:.1} s: the three modules were still together (RMS rate < {} rad/s) for at most {longest_s:.1} s; {} s are needed",
            search.from_s, search.max_rate_rad_s, search.min_duration_s
        ));
    }
    // Which module kept the search from finding a pose: the one whose quietest moment was the
    // least quiet.
    let quietest: Vec<f64> = rms.iter().map(|r| r.iter().copied().fold(f64::INFINITY, f64::min)).collect();
    let k = (0..3).max_by(|&a, &b| quietest[a].total_cmp(&quietest[b])).unwrap_or(0);
    Err(format!(
        "no still pose found after {:.1} s: all three modules must stay still (RMS rate < {} rad/s) for {} s together; the {} module never did (at its stillest {:.2} rad/s)",
        search.from_s,
        search.max_rate_rad_s,
        search.min_duration_s,
        limb.segment_names()[k].replace('_', " "),
        quietest[k]
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rates(t: &[f64], moving: impl Fn(f64) -> bool) -> Vec<f64> {
        t.iter().map(|&t| if moving(t) { 1.0 } else { 0.02 }).collect()
    }

    #[test]
    fn body_still_window_is_the_first_long_enough_run() {
        let t: Vec<f64> = (0..1500).map(|i| i as f64 * 0.01).collect();
        // Still 0–1 s (too short), moving 1–2 s, still 2–6 s, moving after.
        let a = rates(&t, |t| (1.0..2.0).contains(&t) || t > 6.0);
        let b = rates(&t, |t| t > 6.0);
        let c = rates(&t, |t| t > 6.0);
        let (from, to) = find_still_window(Limb::Upper, &t, [&a, &b, &c], &StillSearch::from(0.0)).unwrap();
        // The run, less half the smoothing's width at each end.
        assert!((from - 2.25).abs() < 0.05 && (to - 5.75).abs() < 0.05, "{from} {to}");
        let r = still_rates_rad_s(&t, [&a, &b, &c], from, to);
        assert!(r.iter().all(|&x| x < 0.05), "{r:?}");
        assert!(still_rates_rad_s(&t, [&a, &b, &c], 1.0, 2.0)[0] > 0.9);
    }

    #[test]
    fn body_still_window_names_the_module_that_never_stopped() {
        let t: Vec<f64> = (0..1000).map(|i| i as f64 * 0.01).collect();
        let still = rates(&t, |_| false);
        let moving = rates(&t, |_| true);
        let e = find_still_window(Limb::Lower, &t, [&still, &moving, &still], &StillSearch::from(0.0)).unwrap_err();
        assert!(e.contains("shank module never did"), "{e}");
        // Still together, but never for long enough: said so.
        let short = rates(&t, |t| (t % 3.0) > 1.5);
        let e = find_still_window(Limb::Lower, &t, [&still, &short, &still], &StillSearch::from(0.0)).unwrap_err();
        assert!(e.contains("for at most 1."), "{e}");
    }
}
