//! A sync event recorded by every module of a session (a few taps of the modules held together,
//! or a jump), found by cross-correlating their motion: for modules that logged alone, with no
//! link to carry time beacons.
//!
//! The signal is each module's activity, |‖a‖ − g| in g plus ‖ω‖ / (10 rad/s): zero at rest,
//! sharp at a tap, independent of how a module is turned (modules held together feel the same
//! magnitudes, not the same axes). A segment of the reference module (the first or the last
//! `search_s` of the session): around each of its strongest bursts (6 s windows) it is correlated
//! with the other module's activity over lags of up to `max_lag_s`, on a 10 ms grid first (the
//! sample period: a coarser grid skips the samples of a tap), then on a 1 ms grid within 40 ms of
//! the best lag, the peak refined between grid points by a parabola. An event is accepted when both
//! modules moved (peak activity at least `min_peak`), the correlation is at least
//! `min_correlation`, and no other lag comes close (`max_second_peak_ratio`: repeated taps at a
//! steady beat give side peaks one beat away).

/// How events are searched and when one is accepted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SyncEventSettings {
    /// Length of the segment searched at each end of the session, s.
    pub search_s: f64,
    /// Largest offset between the modules' clocks searched (after the prior alignment), s.
    pub max_lag_s: f64,
    /// Both modules' activity must reach this (g-equivalent).
    pub min_peak: f64,
    /// Normalised correlation at the best lag, at least.
    pub min_correlation: f64,
    /// The best correlation more than this far (s) from the best lag, at most this fraction of it.
    pub max_second_peak_ratio: f64,
}

impl Default for SyncEventSettings {
    fn default() -> Self {
        Self { search_s: 60.0, max_lag_s: 5.0, min_peak: 0.5, min_correlation: 0.6, max_second_peak_ratio: 0.85 }
    }
}

/// One module's samples: time (s, its own clock), accelerometer (m/s², 3 per sample), gyroscope
/// (rad/s, 3 per sample).
#[derive(Clone, Copy, Debug)]
pub struct MotionTrack<'a> {
    pub t_s: &'a [f64],
    pub acc_m_s2: &'a [f32],
    pub gyr_rad_s: &'a [f32],
}

/// An event found in both modules.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventMatch {
    /// When it happened on the reference module's clock (activity-weighted), s.
    pub reference_t_s: f64,
    /// The other module's clock minus the reference's at the event, s.
    pub lag_s: f64,
    /// Normalised correlation at that lag.
    pub correlation: f64,
}

/// The events at the start and the end of a session.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SyncEvents {
    pub start: Option<EventMatch>,
    pub end: Option<EventMatch>,
}

const G_M_S2: f64 = 9.80665;
const GYR_SCALE_RAD_S: f64 = 10.0;
const COARSE_DT_S: f64 = 0.01;
const FINE_DT_S: f64 = 0.001;
/// Half the window correlated around a burst of activity, s.
const EVENT_HALF_WIDTH_S: f64 = 3.0;
const FINE_LAG_S: f64 = 0.04;

/// The activity at each sample.
fn activity(track: &MotionTrack) -> Vec<f64> {
    (0..track.t_s.len())
        .map(|i| {
            let a = &track.acc_m_s2[3 * i..3 * i + 3];
            let w = &track.gyr_rad_s[3 * i..3 * i + 3];
            let a_norm = a.iter().map(|&v| f64::from(v).powi(2)).sum::<f64>().sqrt();
            let w_norm = w.iter().map(|&v| f64::from(v).powi(2)).sum::<f64>().sqrt();
            (a_norm - G_M_S2).abs() / G_M_S2 + w_norm / GYR_SCALE_RAD_S
        })
        .collect()
}

/// A signal given at sample times, read anywhere (linear between samples, 0 outside).
struct Resampler<'a> {
    t_s: &'a [f64],
    v: &'a [f64],
}

impl Resampler<'_> {
    fn at(&self, t: f64) -> f64 {
        let i = self.t_s.partition_point(|&x| x <= t);
        if i == 0 || i == self.t_s.len() {
            return 0.0;
        }
        let (t0, t1) = (self.t_s[i - 1], self.t_s[i]);
        let f = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
        self.v[i - 1] + f * (self.v[i] - self.v[i - 1])
    }
    fn grid(&self, t0: f64, dt: f64, n: usize) -> Vec<f64> {
        (0..n).map(|k| self.at(t0 + k as f64 * dt)).collect()
    }
}

/// Normalised correlation of `a` with `b` shifted by each lag in `lags` (in grid steps: b's
/// grid starts `lag0` steps before a's). Zero-mean over the overlap.
fn correlations(a: &[f64], b: &[f64], lag_steps: usize) -> Vec<f64> {
    let mean_a = a.iter().sum::<f64>() / a.len() as f64;
    let da: Vec<f64> = a.iter().map(|x| x - mean_a).collect();
    let norm_a = da.iter().map(|x| x * x).sum::<f64>().sqrt();
    (0..=2 * lag_steps)
        .map(|k| {
            let w = &b[k..k + a.len()];
            let mean_b = w.iter().sum::<f64>() / w.len() as f64;
            let (mut dot, mut nb) = (0.0, 0.0);
            for (x, y) in da.iter().zip(w) {
                let y = y - mean_b;
                dot += x * y;
                nb += y * y;
            }
            if norm_a > 0.0 && nb > 0.0 {
                dot / (norm_a * nb.sqrt())
            } else {
                0.0
            }
        })
        .collect()
}

/// The best index of `c` with a parabola through its neighbours: (fractional index, value).
fn refined_peak(c: &[f64]) -> (f64, f64) {
    let k = (0..c.len()).max_by(|&i, &j| c[i].total_cmp(&c[j])).unwrap_or(0);
    if k == 0 || k + 1 == c.len() {
        return (k as f64, c[k]);
    }
    let (l, m, r) = (c[k - 1], c[k], c[k + 1]);
    let den = l - 2.0 * m + r;
    let d = if den < 0.0 { (0.5 * (l - r) / den).clamp(-0.5, 0.5) } else { 0.0 };
    (k as f64 + d, m - 0.25 * (l - r) * d)
}

/// Look for the event in the reference segment `[t0, t1]` (reference clock): the other module's
/// clock is near `reference + prior_lag_s`. The candidates are the segment's three strongest
/// bursts of activity (6 s apart); each is correlated over `EVENT_HALF_WIDTH_S` around it.
fn match_segment(
    reference: (&[f64], &[f64]),
    other: (&[f64], &[f64]),
    t0: f64,
    t1: f64,
    prior_lag_s: f64,
    s: &SyncEventSettings,
) -> Option<EventMatch> {
    let ra = Resampler { t_s: reference.0, v: reference.1 };
    let n = ((t1 - t0) / COARSE_DT_S).floor() as usize;
    if n < 10 {
        return None;
    }
    let a = ra.grid(t0, COARSE_DT_S, n);
    let mut taken: Vec<f64> = Vec::new();
    let mut best: Option<EventMatch> = None;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| a[j].total_cmp(&a[i]));
    for i in order {
        if a[i] < s.min_peak || taken.len() == 3 {
            break;
        }
        let t = t0 + i as f64 * COARSE_DT_S;
        if taken.iter().any(|&c| (c - t).abs() < 2.0 * EVENT_HALF_WIDTH_S) {
            continue;
        }
        taken.push(t);
        let w0 = (t - EVENT_HALF_WIDTH_S).max(t0);
        let w1 = (t + EVENT_HALF_WIDTH_S).min(t1);
        if let Some(m) = match_window(&ra, other, w0, w1, prior_lag_s, s) {
            if best.is_none_or(|b| m.correlation > b.correlation) {
                best = Some(m);
            }
        }
    }
    best
}

/// Correlate the reference window `[w0, w1]` with the other module's activity.
fn match_window(
    ra: &Resampler,
    other: (&[f64], &[f64]),
    w0: f64,
    w1: f64,
    prior_lag_s: f64,
    s: &SyncEventSettings,
) -> Option<EventMatch> {
    let ob = Resampler { t_s: other.0, v: other.1 };
    let n = ((w1 - w0) / COARSE_DT_S).floor() as usize;
    let a = ra.grid(w0, COARSE_DT_S, n);
    let lag_steps = (s.max_lag_s / COARSE_DT_S).round() as usize;
    let b = ob.grid(w0 + prior_lag_s - lag_steps as f64 * COARSE_DT_S, COARSE_DT_S, n + 2 * lag_steps);
    if b.iter().copied().fold(0.0, f64::max) < s.min_peak {
        return None;
    }
    let c = correlations(&a, &b, lag_steps);
    let (k, best) = refined_peak(&c);
    let exclusion = (0.3 / COARSE_DT_S).round();
    let second = c
        .iter()
        .enumerate()
        .filter(|(i, _)| (*i as f64 - k).abs() > exclusion)
        .map(|(_, &v)| v)
        .fold(f64::NEG_INFINITY, f64::max);
    if best < s.min_correlation || second > s.max_second_peak_ratio * best {
        return None;
    }
    let coarse_lag_s = prior_lag_s + (k - lag_steps as f64) * COARSE_DT_S;
    // The event's time: activity-weighted (squared, so the taps dominate the rest).
    let w: f64 = a.iter().map(|v| v * v).sum();
    let event_t = w0 + a.iter().enumerate().map(|(i, v)| i as f64 * COARSE_DT_S * v * v).sum::<f64>() / w;

    // Fine: a 1 ms grid over the window, lags within FINE_LAG_S of the coarse one.
    let fine_n = ((w1 - w0) / FINE_DT_S).floor() as usize;
    let fine_steps = (FINE_LAG_S / FINE_DT_S).round() as usize;
    let fa = ra.grid(w0, FINE_DT_S, fine_n);
    let fb = ob.grid(w0 + coarse_lag_s - fine_steps as f64 * FINE_DT_S, FINE_DT_S, fine_n + 2 * fine_steps);
    let fc = correlations(&fa, &fb, fine_steps);
    let (fk, fine_best) = refined_peak(&fc);
    Some(EventMatch {
        reference_t_s: event_t,
        lag_s: coarse_lag_s + (fk - fine_steps as f64) * FINE_DT_S,
        correlation: fine_best.max(best),
    })
}

/// Find the sync events of `other` against `reference`. `prior_lag_s`: what is already known of
/// the other clock minus the reference's (0 when both tracks start when logging started
/// together). The end event is looked for only when the session is longer than two segments.
pub fn find_sync_events(
    reference: &MotionTrack,
    other: &MotionTrack,
    prior_lag_s: f64,
    settings: &SyncEventSettings,
) -> SyncEvents {
    let (Some(&r0), Some(&r1)) = (reference.t_s.first(), reference.t_s.last()) else {
        return SyncEvents::default();
    };
    let (Some(&o0), Some(&o1)) = (other.t_s.first(), other.t_s.last()) else {
        return SyncEvents::default();
    };
    // The stretch both recorded, on the reference clock.
    let (start, stop) = (r0.max(o0 - prior_lag_s), r1.min(o1 - prior_lag_s));
    if stop <= start {
        return SyncEvents::default();
    }
    let ra = activity(reference);
    let oa = activity(other);
    let r = (reference.t_s, ra.as_slice());
    let o = (other.t_s, oa.as_slice());
    let seg = settings.search_s.min(stop - start);
    let first = match_segment(r, o, start, start + seg, prior_lag_s, settings);
    let last = if stop - start > 2.0 * settings.search_s {
        match_segment(r, o, stop - settings.search_s, stop, prior_lag_s, settings)
    } else {
        None
    };
    SyncEvents { start: first, end: last }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testkit::sync_event_simulation::{tapped_session, TapSession};

    #[test]
    fn taps_at_both_ends_give_offset_and_drift() {
        for (k, (ppm, offset_s)) in [(40.0, 0.8), (-40.0, -1.7), (0.0, 0.013)].into_iter().enumerate() {
            let session =
                TapSession { duration_s: 1800.0, other_ppm: ppm, other_offset_s: offset_s, ..Default::default() };
            let (reference, other) = tapped_session(&session, 11 + k as u64);
            let events = find_sync_events(&reference.track(), &other.track(), 0.0, &SyncEventSettings::default());
            let start = events.start.expect("start taps found");
            let end = events.end.expect("end taps found");
            for e in [start, end] {
                let truth = session.true_lag_s(e.reference_t_s);
                assert!((e.lag_s - truth).abs() < 0.003, "{ppm} ppm: lag {} vs {truth}", e.lag_s);
            }
            let drift_ppm = (end.lag_s - start.lag_s) / (end.reference_t_s - start.reference_t_s) * 1e6;
            assert!((drift_ppm - ppm).abs() < 3.0, "{ppm} ppm fitted as {drift_ppm}");
        }
    }

    #[test]
    fn no_event_when_the_modules_did_not_move_together() {
        let session = TapSession { taps_at_start: 0, taps_at_end: 0, ..Default::default() };
        let (reference, other) = tapped_session(&session, 3);
        let events = find_sync_events(&reference.track(), &other.track(), 0.0, &SyncEventSettings::default());
        assert_eq!(events, SyncEvents::default());
        let session = TapSession { independent_motion: true, taps_at_start: 0, taps_at_end: 0, ..Default::default() };
        let (reference, other) = tapped_session(&session, 4);
        let events = find_sync_events(&reference.track(), &other.track(), 0.0, &SyncEventSettings::default());
        assert_eq!(events, SyncEvents::default(), "each module moving on its own is no sync event");
    }
}
