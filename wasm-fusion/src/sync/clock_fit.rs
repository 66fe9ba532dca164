//! A module's clock on the host's time base: offset and drift fitted to time-sync beacons
//! (docs/protocol.md, "Time sync").
//!
//! Each beacon gives a pair: the host's clock when it sent the beacon, and the module's clock
//! when it handled it. The link delays every beacon by a latency that is never negative and
//! jitters by tens of ms over Bluetooth, so the pairs lie on one side of the true line
//! `host = offset + device · (1 − drift)`, below it by the latency. The least-delayed beacons
//! bound the line: the fit is the line above every pair that is closest to them on average
//! (the linear-programming estimate of Moon, Skelly and Towsley, "Estimation and removal of
//! clock skew from network delay measurements", INFOCOM 1999). It is a supporting line of the
//! upper convex hull of the pairs: the hull edge above their mean device time. What remains is
//! the smallest latency, the same for modules on the same kind of link, so modules agree with
//! each other to well under that (the benchmark `clock_sync` measures it).
//!
//! [`ClockFitter`] takes the pairs one at a time (the live worker, a log being read) and keeps
//! the least-delayed pair of each `window_s`, so memory stays bounded on long sessions.

use std::collections::VecDeque;

/// What the fitter keeps and how it fits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClockFitSettings {
    /// Each window of this length (module time) keeps its least-delayed pair, s.
    pub window_s: f64,
    /// Windows kept at most (the oldest go first): 2 h of 5 s windows.
    pub max_windows: usize,
    /// Below this span of module time only the offset is fitted (drift 0), s.
    pub min_drift_span_s: f64,
}

impl Default for ClockFitSettings {
    fn default() -> Self {
        Self { window_s: 5.0, max_windows: 1440, min_drift_span_s: 60.0 }
    }
}

/// A module's clock mapped onto the host's: `host_us = host_ref_us + (device_us − device_ref_us) ·
/// (1 − drift_ppm · 1e-6)` (to first order in the drift).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClockMap {
    pub device_ref_us: u64,
    /// Host time at `device_ref_us`, µs (the host's own time base; the app: Unix µs).
    pub host_ref_us: f64,
    /// How fast the module's clock runs against the host's, parts per million (positive: fast).
    pub drift_ppm: f64,
}

impl ClockMap {
    /// The identity map (a module's own time, as when nothing aligns it).
    pub fn identity() -> Self {
        Self { device_ref_us: 0, host_ref_us: 0.0, drift_ppm: 0.0 }
    }

    /// Host time of a module time, µs.
    pub fn host_us(&self, device_us: u64) -> f64 {
        let dt_us = device_us as f64 - self.device_ref_us as f64;
        self.host_ref_us + dt_us * (1.0 - self.drift_ppm * 1e-6)
    }
}

/// A fit and what it rests on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClockFit {
    pub map: ClockMap,
    /// Pairs seen, and windows the fit used (one pair each).
    pub beacons: usize,
    pub windows: usize,
    /// Module time between the first and the last pair used, s.
    pub span_s: f64,
    /// The drift was fitted (the span was at least `min_drift_span_s`); else it is 0.
    pub drift_fitted: bool,
    /// Median latency of the windows' pairs above the fitted line's smallest one, ms: how much
    /// the link jittered (a few ms on a quiet link; the fit does not depend on it).
    pub median_excess_delay_ms: f64,
}

/// One pair relative to the first: module time (s), host − module time (µs).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Point {
    x_s: f64,
    y_us: f64,
}

/// Collects beacon pairs and fits the clock map.
#[derive(Clone, Debug)]
pub struct ClockFitter {
    settings: ClockFitSettings,
    /// The first pair: the origin of the points (keeps the f64 arithmetic exact to the µs).
    origin: Option<(u64, u64)>,
    /// One point per window, in module-time order; the window index beside it.
    windows: VecDeque<(i64, Point)>,
    beacons: usize,
}

impl ClockFitter {
    pub fn new(settings: ClockFitSettings) -> Self {
        Self { settings, origin: None, windows: VecDeque::new(), beacons: 0 }
    }

    /// Forget everything (the module restarted: its clock began again).
    pub fn reset(&mut self) {
        *self = Self::new(self.settings);
    }

    pub fn beacons(&self) -> usize {
        self.beacons
    }

    /// Add a beacon: the host's clock when it was sent and the module's when it was handled, µs.
    /// Pairs may come in any order.
    pub fn push(&mut self, host_t_us: u64, device_t_us: u64) {
        let (h0, d0) = *self.origin.get_or_insert((host_t_us, device_t_us));
        let x_s = (device_t_us as f64 - d0 as f64) * 1e-6;
        let y_us = (host_t_us as f64 - h0 as f64) - (device_t_us as f64 - d0 as f64);
        self.beacons += 1;
        let w = (x_s / self.settings.window_s).floor() as i64;
        let p = Point { x_s, y_us };
        match self.windows.binary_search_by_key(&w, |(k, _)| *k) {
            // A larger y is a smaller latency: the window keeps its least-delayed pair.
            Ok(i) if self.windows[i].1.y_us < y_us => self.windows[i].1 = p,
            Ok(_) => {}
            Err(i) => {
                self.windows.insert(i, (w, p));
                if self.windows.len() > self.settings.max_windows {
                    self.windows.pop_front();
                }
            }
        }
    }

    /// The fit, or `None` before the first pair.
    pub fn fit(&self) -> Option<ClockFit> {
        let (h0, d0) = self.origin?;
        let pts: Vec<Point> = self.windows.iter().map(|(_, p)| *p).collect();
        let span_s = pts.last()?.x_s - pts.first()?.x_s;
        let drift_fitted = span_s >= self.settings.min_drift_span_s && pts.len() >= 2;
        let (a_us, r) = if drift_fitted { upper_support_line(&pts) } else { (max_y(&pts), 0.0) };
        // y = host − device = a + r·x (x in s, y in µs): r µs per s is −drift in ppm.
        let mut excess: Vec<f64> = pts.iter().map(|p| (a_us + r * p.x_s - p.y_us) * 1e-3).collect();
        excess.sort_by(f64::total_cmp);
        Some(ClockFit {
            map: ClockMap { device_ref_us: d0, host_ref_us: h0 as f64 + a_us, drift_ppm: -r },
            beacons: self.beacons,
            windows: pts.len(),
            span_s,
            drift_fitted,
            median_excess_delay_ms: excess[excess.len() / 2],
        })
    }
}

fn max_y(pts: &[Point]) -> f64 {
    pts.iter().map(|p| p.y_us).fold(f64::NEG_INFINITY, f64::max)
}

/// The line `y = a + r·x` above every point with the least mean distance to them: the edge of
/// their upper convex hull over their mean x (points sorted by x, at least two distinct x).
fn upper_support_line(pts: &[Point]) -> (f64, f64) {
    let mut hull: Vec<Point> = Vec::with_capacity(pts.len());
    for &p in pts {
        while hull.len() >= 2 {
            let (a, b) = (hull[hull.len() - 2], hull[hull.len() - 1]);
            // b is not above the segment a–p: not on the upper hull.
            if (b.x_s - a.x_s) * (p.y_us - a.y_us) - (b.y_us - a.y_us) * (p.x_s - a.x_s) >= 0.0 {
                hull.pop();
            } else {
                break;
            }
        }
        hull.push(p);
    }
    let mean_x = pts.iter().map(|p| p.x_s).sum::<f64>() / pts.len() as f64;
    let i = hull.windows(2).position(|e| e[1].x_s >= mean_x).unwrap_or(0);
    let (p, q) = (hull[i], hull[(i + 1).min(hull.len() - 1)]);
    if q.x_s <= p.x_s {
        return (p.y_us, 0.0);
    }
    let r = (q.y_us - p.y_us) / (q.x_s - p.x_s);
    (p.y_us - r * p.x_s, r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testkit::seeded_rng::SplitMix64;

    /// A module `ppm` fast whose clock read `boot_host_us` … 0 at host time `boot_host_us`; beacons every
    /// `period_s` with a latency of `min_ms` plus an exponential jitter of mean `jitter_ms`.
    fn beacons(ppm: f64, period_s: f64, duration_s: f64, min_ms: f64, jitter_ms: f64, seed: u64) -> Vec<(u64, u64)> {
        let mut rng = SplitMix64::new(seed);
        let boot_host_us = 1_765_962_000_000_000.0;
        let n = (duration_s / period_s) as usize;
        (0..n)
            .map(|i| {
                let sent_us = boot_host_us + 5e6 + i as f64 * period_s * 1e6;
                let latency_us = (min_ms + jitter_ms * -(1.0 - rng.uniform()).ln()) * 1e3;
                let device_us = (sent_us + latency_us - boot_host_us) * (1.0 + ppm * 1e-6);
                (sent_us as u64, device_us as u64)
            })
            .collect()
    }

    fn fit(pairs: &[(u64, u64)]) -> ClockFit {
        let mut f = ClockFitter::new(ClockFitSettings::default());
        for &(h, d) in pairs {
            f.push(h, d);
        }
        f.fit().unwrap()
    }

    #[test]
    fn drift_and_offset_from_jittered_beacons() {
        for (k, ppm) in [-40.0, 0.0, 40.0, 250.0].into_iter().enumerate() {
            let pairs = beacons(ppm, 1.0, 1800.0, 15.0, 40.0, 7 + k as u64);
            let f = fit(&pairs);
            assert!(f.drift_fitted);
            assert!((f.map.drift_ppm - ppm).abs() < 0.5, "{ppm} ppm fitted as {}", f.map.drift_ppm);
            // Where the module's clock reads 30 min, the host clock is known to within the
            // smallest latency (15 ms, which the host cannot see) plus well under 1 ms.
            let device_end_us = 1800e6 * (1.0 + ppm * 1e-6);
            let truth_us = 1_765_962_000_000_000.0 + 1800e6;
            let err_ms = (f.map.host_us(device_end_us as u64) - truth_us) * 1e-3;
            assert!((err_ms + 15.0).abs() < 1.0, "{ppm} ppm: error {err_ms} ms");
            assert!(f.median_excess_delay_ms > 0.0 && f.median_excess_delay_ms < 40.0);
        }
    }

    #[test]
    fn two_modules_agree_to_well_under_the_latency() {
        let a = fit(&beacons(-40.0, 1.0, 1800.0, 15.0, 60.0, 1));
        let b = fit(&beacons(40.0, 1.0, 1800.0, 15.0, 60.0, 2));
        // The same host instant in both modules' clocks, at the end of the session.
        let host_us = 1_765_962_000_000_000.0 + 1800e6;
        let dev = |ppm: f64| ((host_us - 1_765_962_000_000_000.0) * (1.0 + ppm * 1e-6)) as u64;
        let diff_ms = (a.map.host_us(dev(-40.0)) - b.map.host_us(dev(40.0))) * 1e-3;
        assert!(diff_ms.abs() < 1.0, "{diff_ms} ms");
    }

    #[test]
    fn short_spans_fit_the_offset_only_and_order_does_not_matter() {
        let pairs = beacons(40.0, 1.0, 30.0, 10.0, 20.0, 3);
        let f = fit(&pairs);
        assert!(!f.drift_fitted);
        assert_eq!(f.map.drift_ppm, 0.0);
        let mut reversed = beacons(40.0, 1.0, 600.0, 10.0, 20.0, 4);
        let forward = fit(&reversed);
        reversed.reverse();
        let backward = fit(&reversed);
        assert!((forward.map.drift_ppm - backward.map.drift_ppm).abs() < 1e-9);
        assert!((forward.map.host_us(1_000_000) - backward.map.host_us(1_000_000)).abs() < 1e-3);
        assert!(ClockFitter::new(ClockFitSettings::default()).fit().is_none());
    }

    #[test]
    fn memory_is_bounded_and_the_recent_windows_are_kept() {
        let settings = ClockFitSettings { max_windows: 100, ..Default::default() };
        let mut f = ClockFitter::new(settings);
        for (h, d) in beacons(20.0, 0.5, 3600.0, 10.0, 30.0, 5) {
            f.push(h, d);
        }
        let fit = f.fit().unwrap();
        assert_eq!(fit.windows, 100);
        assert_eq!(fit.beacons, 7200);
        assert!((fit.span_s - 99.0 * 5.0).abs() < 6.0);
        assert!((fit.map.drift_ppm - 20.0).abs() < 3.0, "{}", fit.map.drift_ppm);
    }
}
