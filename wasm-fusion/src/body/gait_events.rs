//! Gait events of one foot from its module's sagittal angular rate `g` (toes-up positive, from
//! [`super::sagittal_axis`], zero-phase low-passed) and accelerometer.
//!
//! A gait cycle seen by a foot module: foot flat (g ≈ 0) → heel off, push-off (g < 0, the foot
//! turns toes-down about the toe, fastest at toe off) → swing (one positive lobe: the pitch
//! climbs from its minimum just after toe off to its maximum just before contact) → heel strike
//! (an impact in the accelerometer) → loading response (g < 0, the foot turns down about the
//! heel) → foot flat. Rules (after Mariani et al., J. Biomech. 43:2999, 2010, for the foot):
//!
//! * **swing**: a positive lobe of g turning the foot by at least `min_swing_deg` with a peak of
//!   at least `min_swing_peak_rad_s`;
//! * **toe off**: the minimum of g (fastest toes-down turn) in the `toe_off_search_s` before the
//!   swing, refined by a parabola through three samples;
//! * **heel strike**: the heel's contact, the first impact after the terminal-swing deceleration:
//!   in the window from `hs_window_s.0` before the swing's end (the pitch maximum) to
//!   `hs_window_s.1` after it — for a module on the heel counter only up to the loading
//!   response's fastest toes-down turn (`impact_before_loading_turn`: the foot rotates about the
//!   heel until the forefoot lands, and that forefoot slap, the largest impact a module at the
//!   back of the shoe sees, comes only after it) — the first sample whose
//!   change of acceleration from the previous sample reaches half the window's largest change,
//!   minus half a sample (the contact lies between the two samples); without a change of at
//!   least `min_impact_m_s2` the pitch maximum is taken;
//! * **first and last steps** of a walk (gait initiation from standing, the step into standing
//!   still) turn the foot less than a step of steady walking (the last one 15–20°, 1.5–2 rad/s):
//!   a positive lobe of at least `min_end_step_deg` and `min_end_step_peak_rad_s` counts as a
//!   swing too when it opens or closes a walk: a full swing of a walk (two or more full swings,
//!   each within `max_stride_s` of the next) follows (precedes) it within `max_stride_s`, none
//!   precedes (follows) it, and the foot is still on the open side (0.3 s within 1 s). Foot only:
//!   a shank's first and last swings are as large as the others;
//! * **foot flat**: g back above `flat_fraction` of the loading response's minimum; **heel off**:
//!   the last time before the push-off that g was above `flat_fraction` of its minimum. Without a
//!   flat phase (running, shuffling) both are absent.
//!
//! A **shank** module (Salarian et al., IEEE TBME 51:1434, 2004; Aminian et al., J. Biomech.
//! 35:689, 2002) sees the same swing lobe (the shank swings forward, ankle first), but no flat
//! phase: in stance it rotates backwards like an inverted pendulum, fastest just after heel
//! strike (loading) and at toe off (knee flexion in pre-swing). So toe off is found as for the
//! foot (the minimum of g before the swing), heel strike is anchored on the minimum of g just
//! after the swing and then timed by the impact; foot flat and heel off are not observable.

use super::foot_placement::Placement;

/// The segment the module is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Segment {
    Foot,
    Shank,
}

impl Segment {
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "foot" => Some(Self::Foot),
            "shank" => Some(Self::Shank),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Foot => "foot",
            Self::Shank => "shank",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitEventSettings {
    /// Where the module sits; `None`: on the foot, where found from the data
    /// ([`super::foot_placement`]); `segment` and its `hs_window_s` follow from the placement.
    pub placement: Option<Placement>,
    pub segment: Segment,
    /// Cut-off of the gyroscope low-pass that finds the swings, Hz.
    pub gyr_lowpass_hz: f64,
    /// Cut-off of the gyroscope low-pass that times the events, Hz (at most 0.35 × the rate).
    /// Higher than the first: a low cut-off moves the extremum of an asymmetric peak (the
    /// push-off's rate grows for 0.2 s and collapses within 0.05 s at toe off).
    pub gyr_timing_hz: f64,
    pub min_swing_deg: f64,
    pub min_swing_peak_rad_s: f64,
    /// The smaller turn and peak a first or last step of a walk may have (see the rules).
    pub min_end_step_deg: f64,
    pub min_end_step_peak_rad_s: f64,
    pub toe_off_search_s: f64,
    /// Impact search window around the heel strike's anchor (foot: the pitch maximum at the
    /// swing's end, and the window ends earlier at the loading response's rate minimum; shank:
    /// the rate minimum after the swing), s: (before, after).
    pub hs_window_s: (f64, f64),
    /// Shank: the heel strike's rate minimum is searched this long after the swing lobe, s.
    pub shank_hs_search_s: f64,
    /// Smallest change of acceleration between two samples that counts as an impact, m/s².
    pub min_impact_m_s2: f64,
    pub flat_fraction: f64,
    /// Count a stride only when the foot lands toes up and leaves toes down (pitch at heel strike
    /// above 0, pitch at toe off below), as in heel-first walking: leg swings while sitting or standing make
    /// swing-like lobes too. Switch off for toe walking. For a shank: it lands tilted forward
    /// (ankle ahead of the knee) and leaves tilted back.
    pub heel_first_contact: bool,
    /// Foot: the heel strike's impact is searched only up to the loading response's fastest
    /// toes-down turn, so the forefoot slap after it (a heel-counter module's largest impact) is
    /// not taken for contact. Off elsewhere: a foot that lands nearly flat turns toes down just
    /// before contact, and the cut would end the window before its impact (gaitmap's 4 × 10 m
    /// walk: 40–60 ms early with it).
    pub impact_before_loading_turn: bool,
    /// Strides outside these durations are not counted (a pause, a stumble), s.
    pub min_stride_s: f64,
    pub max_stride_s: f64,
}

impl Default for GaitEventSettings {
    fn default() -> Self {
        Self {
            placement: None,
            segment: Segment::Foot,
            gyr_lowpass_hz: 8.0,
            gyr_timing_hz: 20.0,
            min_swing_deg: 20.0,
            min_swing_peak_rad_s: 1.5,
            min_end_step_deg: 8.0,
            min_end_step_peak_rad_s: 0.8,
            toe_off_search_s: 0.35,
            hs_window_s: (0.06, 0.12),
            shank_hs_search_s: 0.15,
            min_impact_m_s2: 5.0,
            flat_fraction: 0.05,
            heel_first_contact: true,
            impact_before_loading_turn: false,
            min_stride_s: 0.5,
            max_stride_s: 2.5,
        }
    }
}

impl GaitEventSettings {
    /// The defaults for a module on `segment`. The shank's anchor (its loading-response rate
    /// minimum) comes 10–30 ms after the contact, the foot's (its pitch maximum) just before; the
    /// shank's window starts only 40 ms before its anchor because in terminal swing the shank
    /// decelerates hard (changes of 20 m/s² between samples at 50 Hz, as large as the impact's).
    pub fn for_segment(segment: Segment) -> Self {
        match segment {
            Segment::Foot => Self { placement: Some(Placement::Foot), ..Self::default() },
            Segment::Shank => {
                Self { placement: Some(Placement::Shank), segment, hs_window_s: (0.04, 0.03), ..Self::default() }
            }
        }
    }

    /// The defaults for a module at `placement`.
    pub fn for_placement(placement: Placement) -> Self {
        Self {
            placement: Some(placement),
            impact_before_loading_turn: placement == Placement::HeelCounter,
            ..Self::for_segment(placement.segment())
        }
    }
}

/// The events of one swing and the stance before the next, s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingEvents {
    pub toe_off_s: f64,
    pub heel_strike_s: f64,
    /// Whether the heel strike came from an impact (else from its anchor: the foot's pitch
    /// maximum, the shank's rate minimum).
    pub impact: bool,
    /// Foot flat and heel off of the stance after this heel strike.
    pub foot_flat_s: Option<f64>,
    pub heel_off_s: Option<f64>,
    /// The swing lobe: first sample above zero and first after it at or below, and its turn, °.
    pub lobe: (usize, usize),
    pub turn_deg: f64,
    /// Accepted by the first/last-step rule (a smaller turn than a full swing), or found by
    /// the foot's displacement.
    pub end_step: bool,
    /// Found by the foot's displacement between two still phases, not by a swing lobe
    /// ([`super::displacement_steps`]); `lobe` is then the move between them.
    pub from_displacement: bool,
}

/// Linear interpolation of the time where `g` crosses `level` between samples i−1 and i.
fn crossing(t: &[f64], g: &[f64], i: usize, level: f64) -> f64 {
    let (g0, g1) = (g[i - 1] - level, g[i] - level);
    if g1 == g0 {
        return t[i];
    }
    t[i - 1] + (t[i] - t[i - 1]) * (g0 / (g0 - g1))
}

/// Time of the minimum of `g` over `range`, refined by a parabola through its neighbours.
fn minimum(t: &[f64], g: &[f64], range: std::ops::Range<usize>) -> Option<(usize, f64)> {
    let i = range.clone().min_by(|&a, &b| g[a].total_cmp(&g[b]))?;
    if i == 0 || i + 1 >= g.len() || !range.contains(&i) {
        return Some((i, t[i]));
    }
    let (a, b, c) = (g[i - 1], g[i], g[i + 1]);
    let denom = a - 2.0 * b + c;
    let offset = if denom > 0.0 { (0.5 * (a - c) / denom).clamp(-0.5, 0.5) } else { 0.0 };
    let dt = if offset >= 0.0 { t[i + 1] - t[i] } else { t[i] - t[i - 1] };
    Some((i, t[i] + offset * dt))
}

/// Detect the swings and their events. `g_swing_rad_s` and `g_timing_rad_s` are the sagittal
/// rate low-passed at `gyr_lowpass_hz` and at `gyr_timing_hz`, `acc_m_s2` the raw
/// accelerometer, `t_s` strictly increasing at a roughly constant step `dt_s`.
pub fn detect_swings(
    t_s: &[f64],
    g_swing_rad_s: &[f64],
    g_timing_rad_s: &[f64],
    acc_m_s2: &[[f64; 3]],
    dt_s: f64,
    s: &GaitEventSettings,
) -> Vec<SwingEvents> {
    let n = t_s.len();
    let index_at = |time: f64| t_s.partition_point(|&x| x < time).min(n);
    let g_rad_s = g_timing_rad_s;
    // Impact signal: the change of the acceleration from the previous sample. Contact stops
    // the heel within a few milliseconds, faster than any swing motion changes.
    let impact: Vec<f64> = (0..n)
        .map(|i| {
            if i == 0 {
                0.0
            } else {
                (0..3).map(|c| (acc_m_s2[i][c] - acc_m_s2[i - 1][c]).powi(2)).sum::<f64>().sqrt()
            }
        })
        .collect();

    // Positive lobes: (first index above 0, first index after it at or below 0).
    let mut lobes = Vec::new();
    let mut start = None;
    let g_swing = g_swing_rad_s;
    for i in 1..n {
        if g_swing[i] > 0.0 && g_swing[i - 1] <= 0.0 {
            start = Some(i);
        } else if g_swing[i] <= 0.0 && g_swing[i - 1] > 0.0 {
            if let Some(a) = start.take() {
                lobes.push((a, i));
            }
        }
    }
    let measure = |&(a, b): &(usize, usize)| {
        let turn: f64 = g_swing[a..b].iter().sum::<f64>() * dt_s;
        let peak = g_swing[a..b].iter().cloned().fold(0.0, f64::max);
        (turn.to_degrees(), peak)
    };
    let full: Vec<(usize, usize)> = lobes
        .iter()
        .copied()
        .filter(|l| {
            let (turn, peak) = measure(l);
            turn >= s.min_swing_deg && peak >= s.min_swing_peak_rad_s
        })
        .collect();
    // First and last steps: a smaller lobe that opens or closes a walk of full swings, with the
    // foot still on its open side (at least 0.3 s within 1 s).
    let still = |from_s: f64, to_s: f64| {
        let (i0, i1) = (index_at(from_s.max(t_s[0])), index_at(to_s).min(n));
        let need = (0.3 / dt_s) as usize;
        let mut run = 0;
        (i0..i1).any(|i| {
            run = if g_swing[i].abs() < 0.3 { run + 1 } else { 0 };
            run >= need
        })
    };
    // Full swings in a walk of at least two of them (each within a stride of the next): what a
    // first or last step must open or close (lone leg swings are not a walk).
    let walk_s = s.max_stride_s;
    let in_walk = |k: usize| {
        let near = |i: usize, j: usize| t_s[full[j].0] - t_s[full[i].1 - 1] <= walk_s;
        (k > 0 && near(k - 1, k)) || (k + 1 < full.len() && near(k, k + 1))
    };
    let walking: Vec<(usize, usize)> = (0..full.len()).filter(|&k| in_walk(k)).map(|k| full[k]).collect();
    let mut swings = full.clone();
    // A shank's walk starts and ends without a distinct small step (its swings are all large).
    let end_steps = if s.segment == Segment::Foot { lobes.as_slice() } else { &[] };
    for l in end_steps {
        let (turn, peak) = measure(l);
        if full.contains(l) || turn < s.min_end_step_deg || peak < s.min_end_step_peak_rad_s {
            continue;
        }
        let (ta, tb) = (t_s[l.0], t_s[l.1 - 1]);
        let after = walking.iter().any(|f| t_s[f.0] > tb && t_s[f.0] - tb <= s.max_stride_s);
        let before = walking.iter().any(|f| t_s[f.1 - 1] < ta && ta - t_s[f.1 - 1] <= s.max_stride_s);
        let first = after && !before && still(ta - 1.0, ta);
        let last = before && !after && still(tb, tb + 1.0);
        if first || last {
            swings.push(*l);
        }
    }
    swings.sort();

    let mut out: Vec<SwingEvents> = Vec::with_capacity(swings.len());
    // Index of each toe off's minimum (None when the swing had no push-off minimum).
    let mut toe_off_index: Vec<Option<usize>> = Vec::with_capacity(swings.len());
    for (j, &(a, b)) in swings.iter().enumerate() {
        let previous_end = if j > 0 { swings[j - 1].1 } else { 0 };
        let next_start = swings.get(j + 1).map_or(n, |w| w.0);
        // Toe off: fastest toes-down turn before the swing.
        let from = index_at(t_s[a] - s.toe_off_search_s).max(previous_end);
        let (toe_off_s, to_index) = match minimum(t_s, g_rad_s, from..a) {
            Some((i, time)) if g_rad_s[i] < 0.0 => (time, Some(i)),
            _ => (crossing(t_s, g_rad_s, a, 0.0), None),
        };
        toe_off_index.push(to_index);
        // Heel strike: the impact around an anchor. Foot: the pitch maximum, where the finer
        // rate crosses zero near the swing lobe's end. Shank: the fastest backward turn just
        // after the swing (the loading response), Salarian's heel strike.
        let anchor_s = match s.segment {
            Segment::Foot => {
                let near = index_at(t_s[b] - 0.05).max(a + 1)..index_at(t_s[b] + 0.05).min(n);
                near.clone()
                    .find(|&i| g_rad_s[i] <= 0.0 && g_rad_s[i - 1] > 0.0)
                    .map_or_else(|| crossing(t_s, g_swing, b, 0.0), |i| crossing(t_s, g_rad_s, i, 0.0))
            }
            Segment::Shank => {
                let after = b..index_at(t_s[b] + s.shank_hs_search_s).min(next_start).max(b + 1).min(n);
                match minimum(t_s, g_rad_s, after) {
                    Some((i, time)) if g_rad_s[i] < 0.0 => time,
                    _ => crossing(t_s, g_swing, b, 0.0),
                }
            }
        };
        let w0 = index_at(anchor_s - s.hs_window_s.0).max(a);
        let mut w1 = index_at(anchor_s + s.hs_window_s.1).min(next_start);
        if s.segment == Segment::Foot && s.impact_before_loading_turn {
            // Heel contact comes before the loading response's fastest toes-down turn; the
            // forefoot slap after it.
            let from = index_at(anchor_s).min(w1);
            if let Some((i, _)) = minimum(t_s, g_rad_s, from..w1) {
                if g_rad_s[i] < 0.0 {
                    w1 = w1.min(i + 1).max(index_at(anchor_s + 0.02).min(w1));
                }
            }
        }
        let peak = if w0 < w1 { impact[w0..w1].iter().cloned().fold(0.0, f64::max) } else { 0.0 };
        let (heel_strike_s, from_impact) = if peak >= s.min_impact_m_s2 {
            let i = (w0..w1).find(|&i| impact[i] >= 0.5 * peak).unwrap_or(w0);
            (t_s[i] - 0.5 * dt_s, true)
        } else {
            (anchor_s, false)
        };
        out.push(SwingEvents {
            toe_off_s,
            heel_strike_s,
            impact: from_impact,
            foot_flat_s: None,
            heel_off_s: None,
            lobe: (a, b),
            turn_deg: measure(&(a, b)).0,
            end_step: !full.contains(&(a, b)),
            from_displacement: false,
        });
    }
    // Foot flat and heel off of each stance between a heel strike and the next toe off (a
    // shank has no flat phase to see them by).
    let stances = if s.segment == Segment::Foot { out.len().saturating_sub(1) } else { 0 };
    for j in 0..stances {
        let hs = index_at(out[j].heel_strike_s);
        let Some(pmin) = toe_off_index[j + 1] else { continue };
        if hs + 2 >= pmin {
            continue;
        }
        let loading_end = index_at(out[j].heel_strike_s + 0.3).min(pmin);
        let Some((lmin, _)) = minimum(t_s, g_rad_s, hs..loading_end) else { continue };
        if g_rad_s[lmin] >= 0.0 || lmin >= pmin {
            continue;
        }
        let ff_level = s.flat_fraction * g_rad_s[lmin];
        let ho_level = s.flat_fraction * g_rad_s[pmin];
        let ff = (lmin + 1..=pmin).find(|&i| g_rad_s[i] >= ff_level).map(|i| crossing(t_s, g_rad_s, i, ff_level));
        let ho =
            (lmin + 1..=pmin).rev().find(|&i| g_rad_s[i - 1] >= ho_level).map(|i| crossing(t_s, g_rad_s, i, ho_level));
        if let (Some(ff), Some(ho)) = (ff, ho) {
            if ff < ho {
                out[j].foot_flat_s = Some(ff);
                out[j].heel_off_s = Some(ho);
            }
        }
    }
    out
}
