//! Gait analysis of one foot (or shank) module: the time base (gaps filled and reported), where
//! the module sits, the swing axis and its direction (several cues, a confidence), events,
//! strides with their temporal and (from a foot) spatial metrics, turns and the first and last
//! steps flagged, foot pitch, motor activity, and the JSON report of `npm run gait` — with a
//! reason whenever no stride was found.

use nalgebra::Vector3;

use super::displacement_steps::{displacement_steps, still_runs, DisplacementStepSettings};
use super::foot_pitch::{foot_pitch_deg, module_orientations, value_at};
use super::foot_placement::{placement_on_foot, segment_from_stance_rate, stance_least_rate_rad_s, Placement};
use super::foot_trajectory::{stride_trajectory, zero_velocity_index, StrideTrajectory};
use super::gait_events::{detect_swings, GaitEventSettings, Segment, SwingEvents};
use super::gait_time_base::{even_samples, EvenSamples, TimeGap, MAX_BRIDGED_GAP_S};
use super::motor_activity::{motor_activity, ActivitySettings, MotorActivity};
use super::sagittal_axis::sagittal_axis;
use super::swing_direction::{weigh, SwingDirection};
use super::zero_phase_lowpass::zero_phase_lowpass3;
use crate::filters::SampleSeries;
use crate::json::Json;
use crate::orientation::Orientation;

/// Lowest sampling rate accepted, Hz (the push-off and the impact need ≥ 50 Hz).
pub const MIN_RATE_HZ: f64 = 50.0;
/// Shortest recording accepted, s.
pub const MIN_DURATION_S: f64 = 3.0;
/// A stride turning the foot more than this about the vertical is a turn, degrees.
pub const TURN_DEG: f64 = 20.0;
/// Stance shares (heel strike → toe off) that a right swing direction gives, %.
const PLAUSIBLE_STANCE_PCT: (f64, f64) = (45.0, 82.0);
/// Stance shares a stride of walking can have, %: walking has double support, so stance > 50 %
/// (healthy 58–64 %, pathological gait up to ~85 %); the margin allows for event timing errors.
/// Outside: not a stride of walking (leg swings while standing, a reversed swing direction).
const WALKING_STANCE_PCT: (f64, f64) = (35.0, 90.0);
/// Forward travel per stride that votes fully, m.
const CLEAR_TRAVEL_M: f64 = 0.3;

/// One stride, heel strike to the next heel strike of the same foot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stride {
    pub heel_strike_s: f64,
    pub foot_flat_s: Option<f64>,
    pub heel_off_s: Option<f64>,
    pub toe_off_s: f64,
    pub next_heel_strike_s: f64,
    pub stride_time_s: f64,
    /// Steps per minute (two steps per stride).
    pub cadence_steps_min: f64,
    pub stance_pct: f64,
    pub swing_pct: f64,
    /// Foot pitch (toes up positive) at heel strike and toe off, degrees; for a shank its
    /// inclination (ankle ahead of the knee positive, 0 standing upright).
    pub pitch_heel_strike_deg: f64,
    pub pitch_toe_off_deg: f64,
    /// Whether the heel strike was timed by its impact (else by the pitch maximum).
    pub heel_strike_from_impact: bool,
    /// From the foot's trajectory (zero-velocity updates; `None` for a shank, or where the foot
    /// never stood still): stride length and speed, the module's highest rise above the line
    /// between its two stance positions.
    pub stride_length_m: Option<f64>,
    pub speed_m_s: Option<f64>,
    pub max_height_m: Option<f64>,
    /// Turn about the vertical over the stride, degrees (counter-clockwise positive).
    pub heading_change_deg: f64,
    /// |heading change| > `TURN_DEG`: kept apart from straight walking in the summary.
    pub turn: bool,
    /// Starts with the first heel strike of a walk (gait initiation) / ends with the last
    /// (the step into standing).
    pub first: bool,
    pub last: bool,
}

/// How the time stamps were: gaps found and what became of them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TimeGaps {
    pub gaps: Vec<TimeGap>,
    pub repeated_time_stamps: usize,
    /// Strides left out because they span a gap longer than `MAX_BRIDGED_GAP_S`.
    pub strides_dropped: usize,
}

#[derive(Clone, Debug)]
pub struct GaitAnalysis {
    /// The segment the module was analysed as.
    pub segment: Segment,
    pub placement: Placement,
    /// Whether the placement was found from the data (else given).
    pub placement_found: bool,
    /// The stances' least rotation rate (lower tercile), rad/s: what tells a foot, still at foot
    /// flat, from a shank ([`super::foot_placement`]); `None` without two consecutive swings.
    pub stance_least_rate_rad_s: Option<f64>,
    pub rate_hz: f64,
    /// The foot's medio-lateral axis in the sensor frame (positive = toes up) and the share of
    /// the rotation about it.
    pub sagittal_axis_sensor: Vector3<f64>,
    pub sagittal_share: f64,
    pub swing_direction: SwingDirection,
    pub swings: Vec<SwingEvents>,
    /// Each swing's place in its walk: "first" (gait initiation), "walking", "last" (the step
    /// into standing), "single" (alone).
    pub swing_kinds: Vec<&'static str>,
    pub strides: Vec<Stride>,
    /// Why there are no strides (`None` when there are).
    pub reason: Option<String>,
    /// What a user must not miss about the analysis (e.g. a foot module that looks like a shank's).
    pub warnings: Vec<String>,
    /// Stride candidates left out: not landing toes up and leaving toes down; a stance share no
    /// walking has (`WALKING_STANCE_PCT`).
    pub rejected_not_heel_first: usize,
    pub rejected_stance: usize,
    pub time_gaps: TimeGaps,
    /// Foot pitch (or shank inclination) per recorded sample, degrees.
    pub pitch_deg: Vec<f64>,
    /// The vertical the pitch is measured from, in the sensor frame (unit): the mean "up" while
    /// the foot was flat (or the shank stood upright).
    pub up_sensor: Vector3<f64>,
    pub activity: MotorActivity,
}

/// Shortest still period that counts as standing (the shank's vertical), s.
const MIN_STANDING_S: f64 = 0.5;
/// Rates below this count as still, rad/s.
const STILL_RATE_RAD_S: f64 = 0.3;

/// Runs of at least `MIN_STANDING_S` where the module turned slower than `STILL_RATE_RAD_S`.
fn standing_ranges(gyr_rad_s: &[[f64; 3]], dt_s: f64) -> Vec<std::ops::Range<usize>> {
    let rate: Vec<f64> = gyr_rad_s.iter().map(|w| Vector3::from(*w).norm()).collect();
    still_runs(&rate, STILL_RATE_RAD_S, (MIN_STANDING_S / dt_s).ceil() as usize)
}

/// A stride candidate before the heel-first rule: (swing index, stance %, pitch at heel strike,
/// pitch at toe off).
type Pair = (usize, f64, f64, f64);

/// Everything one candidate swing direction gives: its swings, pitch, strides and the cues.
struct Candidate {
    axis: Vector3<f64>,
    swings: Vec<SwingEvents>,
    pitch_deg: Vec<f64>,
    up: Vector3<f64>,
    /// Stride candidates before the heel-first rule: (swing index, stance %, pitch HS, pitch TO).
    pairs: Vec<Pair>,
    trajectories: Vec<Option<StrideTrajectory>>,
}

struct Signals<'a> {
    even: &'a EvenSamples,
    gyr_lp: Vec<[f64; 3]>,
    orientations: Vec<Orientation>,
    settings: GaitEventSettings,
}

impl Signals<'_> {
    fn index_at(&self, time: f64) -> usize {
        self.even.t_s.partition_point(|&x| x < time)
    }

    /// The zero-velocity instant of the stance after swing `j`.
    fn stance_zero_velocity(&self, swings: &[SwingEvents], j: usize) -> Option<usize> {
        let from = self.index_at(swings[j].heel_strike_s + 0.05);
        let to = match swings.get(j + 1) {
            Some(next) => self.index_at(next.toe_off_s - 0.05),
            None => self.index_at(swings[j].heel_strike_s + 1.0).min(self.even.t_s.len()),
        };
        (from < to).then(|| zero_velocity_index(&self.even.gyr_rad_s, self.even.dt_s, from..to)).flatten()
    }

    /// The analysis with swing axis `axis`; with `displacement_steps`, a foot's steps that show
    /// no toes-up turn are added from its displacement (left out of the votes on the axis' sign,
    /// which compare the swing lobes).
    fn candidate(&self, axis: Vector3<f64>, with_displacement_steps: bool) -> Result<Candidate, String> {
        let (even, s) = (self.even, &self.settings);
        let sagittal = |w: &[f64; 3]| Vector3::from(*w).dot(&axis);
        let g_swing: Vec<f64> = self.gyr_lp.iter().map(sagittal).collect();
        let g_timing: Vec<f64> =
            zero_phase_lowpass3(&even.gyr_rad_s, even.dt_s, s.gyr_timing_hz.min(0.35 * even.rate_hz))
                .iter()
                .map(sagittal)
                .collect();
        let mut swings = detect_swings(&even.t_s, &g_swing, &g_timing, &even.acc_m_s2, even.dt_s, s);
        if with_displacement_steps && s.segment == Segment::Foot {
            let settings = DisplacementStepSettings::default();
            swings.extend(displacement_steps(
                &even.t_s,
                &even.acc_m_s2,
                &even.gyr_rad_s,
                &g_timing,
                even.dt_s,
                &swings,
                &settings,
            ));
            swings.sort_by(|a, b| a.heel_strike_s.total_cmp(&b.heel_strike_s));
        }
        let flat: Vec<std::ops::Range<usize>> = match s.segment {
            Segment::Foot => swings
                .iter()
                .filter_map(|w| Some(self.index_at(w.foot_flat_s?)..self.index_at(w.heel_off_s?)))
                .filter(|r| !r.is_empty())
                .collect(),
            Segment::Shank => standing_ranges(&self.gyr_lp, even.dt_s),
        };
        let (mut pitch_deg, up) = foot_pitch_deg(&self.orientations, &even.gyr_rad_s, &axis, &flat)?;
        if s.segment == Segment::Foot {
            level_at_foot_flat(&mut pitch_deg, &flat);
        }
        let mut pairs = Vec::new();
        for j in 0..swings.len().saturating_sub(1) {
            let (this, next) = (&swings[j], &swings[j + 1]);
            // A step found by the foot's displacement is an event, not a stride's end: a
            // shuffle's timing is not walking's, and a leg moved while standing moves the foot too.
            if this.from_displacement || next.from_displacement {
                continue;
            }
            let stride_time_s = next.heel_strike_s - this.heel_strike_s;
            if stride_time_s < s.min_stride_s || stride_time_s > s.max_stride_s || next.toe_off_s <= this.heel_strike_s
            {
                continue;
            }
            let stance_pct = 100.0 * (next.toe_off_s - this.heel_strike_s) / stride_time_s;
            let hs = value_at(&even.t_s, &pitch_deg, this.heel_strike_s);
            let to = value_at(&even.t_s, &pitch_deg, next.toe_off_s);
            pairs.push((j, stance_pct, hs, to));
        }
        let trajectories = match s.segment {
            Segment::Foot => {
                let forward = up.cross(&axis).try_normalize(1e-6).unwrap_or_else(Vector3::x);
                let zv: Vec<Option<usize>> = (0..swings.len()).map(|j| self.stance_zero_velocity(&swings, j)).collect();
                pairs
                    .iter()
                    .map(|&(j, ..)| match (zv[j], zv[j + 1]) {
                        (Some(a), Some(b)) => {
                            stride_trajectory(&even.acc_m_s2, &even.gyr_rad_s, even.dt_s, a, b, &forward)
                        }
                        _ => None,
                    })
                    .collect()
            }
            Segment::Shank => vec![None; pairs.len()],
        };
        Ok(Candidate { axis, swings, pitch_deg, up, pairs, trajectories })
    }
}

/// A foot is flat in mid-stance: its pitch there is 0 by definition. The pitch from the
/// orientation filter drifts where the gyroscope cannot be trusted (a long gap in the time
/// stamps, a bias); a baseline through its values at the middle of each flat phase (linear in
/// between, constant beyond the first and last) is taken off, as a zero-velocity update does for
/// the velocity.
fn level_at_foot_flat(pitch_deg: &mut [f64], flat: &[std::ops::Range<usize>]) {
    let mut knots: Vec<(usize, f64)> = flat
        .iter()
        .map(|r| (r.start + r.end) / 2)
        .filter(|&i| i < pitch_deg.len())
        .map(|i| (i, pitch_deg[i]))
        .collect();
    knots.sort_by_key(|k| k.0);
    knots.dedup_by_key(|k| k.0);
    let Some((&first, &last)) = knots.first().zip(knots.last()) else {
        return;
    };
    let mut k = 0;
    for (i, p) in pitch_deg.iter_mut().enumerate() {
        while k + 1 < knots.len() && knots[k + 1].0 <= i {
            k += 1;
        }
        let base = if i <= first.0 {
            first.1
        } else if i >= last.0 {
            last.1
        } else {
            let ((i0, p0), (i1, p1)) = (knots[k], knots[k + 1]);
            p0 + (p1 - p0) * (i - i0) as f64 / (i1 - i0) as f64
        };
        *p -= base;
    }
}

/// Votes of one candidate (`plus`) against its reverse (`minus`) on the cues that compare them.
fn compare(
    plus: &Candidate,
    minus: &Candidate,
    gyr_lp: &[[f64; 3]],
    dt_s: f64,
    segment: Segment,
) -> Vec<(&'static str, f64)> {
    let fraction = |c: &Candidate, f: &dyn Fn(&Pair) -> bool| {
        if c.pairs.is_empty() {
            0.0
        } else {
            c.pairs.iter().filter(|p| f(p)).count() as f64 / c.pairs.len() as f64
        }
    };
    let plausible = |p: &Pair| (PLAUSIBLE_STANCE_PCT.0..=PLAUSIBLE_STANCE_PCT.1).contains(&p.1);
    let heel_first = |p: &Pair| p.2 > 0.0 && p.3 < 0.0;
    let mut votes = vec![
        ("stance share", fraction(plus, &plausible) - fraction(minus, &plausible)),
        ("heel first", fraction(plus, &heel_first) - fraction(minus, &heel_first)),
    ];
    if segment == Segment::Foot {
        // A full swing lobe with a still foot within 40 ms of either end.
        let near = (0.04 / dt_s).ceil() as usize;
        let still = |i: usize| Vector3::from(gyr_lp[i]).norm() < 0.5;
        let touches = |c: &Candidate| {
            let full: Vec<&SwingEvents> = c.swings.iter().filter(|w| !w.end_step).collect();
            if full.is_empty() {
                return 0.0;
            }
            let n = gyr_lp.len();
            let hit = |w: &&SwingEvents| {
                let (a, b) = w.lobe;
                (a.saturating_sub(near)..a).chain(b..(b + near).min(n)).any(still)
            };
            full.iter().filter(|w| hit(w)).count() as f64 / full.len() as f64
        };
        votes.push(("flat phases", touches(minus) - touches(plus)));
        let travel: Vec<f64> = plus.trajectories.iter().flatten().map(|t| t.forward_m).collect();
        if !travel.is_empty() {
            let mut v = travel.clone();
            v.sort_by(f64::total_cmp);
            votes.push(("forward travel", (v[v.len() / 2] / CLEAR_TRAVEL_M).clamp(-1.0, 1.0)));
        }
    }
    votes
}

/// Analyse one foot or shank module's recording (the magnetometer is not used). Where the module
/// sits is `settings.placement`, or found from the data when that is `None`.
pub fn analyse_gait(series: &SampleSeries, settings: &GaitEventSettings) -> Result<GaitAnalysis, String> {
    let even = even_samples(series)?;
    let rate_hz = even.rate_hz;
    let duration = even.t_s[even.t_s.len() - 1] - even.t_s[0];
    if rate_hz < 0.98 * MIN_RATE_HZ {
        return Err(format!("sampling rate {rate_hz:.1} Hz is below {MIN_RATE_HZ} Hz"));
    }
    if duration < MIN_DURATION_S {
        return Err(format!("too short: {duration:.2} s (need at least {MIN_DURATION_S} s of walking data)"));
    }
    if let Some(i) = (0..series.len()).find(|&i| {
        !series.acc_m_s2[3 * i..3 * i + 3].iter().chain(&series.gyr_rad_s[3 * i..3 * i + 3]).all(|v| v.is_finite())
    }) {
        return Err(format!("sample {i} is not a finite number (NaN or infinite)"));
    }
    let dt_s = even.dt_s;
    let gyr_lp = zero_phase_lowpass3(&even.gyr_rad_s, dt_s, settings.gyr_lowpass_hz);
    let stance_least_rate_rad_s = stance_least_rate_rad_s(&gyr_lp, dt_s);
    // A shank is never assumed: a foot is, unless given (the least stance rate overlaps between
    // real feet, up to 0.43 rad/s in IPOL 2023, and the simulated shank, from 0.40 rad/s); a
    // recording without a still stance is said to look like a shank's.
    let (mut placement, placement_found) = match settings.placement {
        Some(p) => (p, false),
        None => (Placement::Foot, true),
    };
    let mut warnings = Vec::new();
    if placement.segment() == Segment::Foot && segment_from_stance_rate(stance_least_rate_rad_s) == Segment::Shank {
        warnings.push(format!(
            "the module never stood still in a stance (least rate {:.2} rad/s): if it is on the shank, give the placement shank (--placement shank)",
            stance_least_rate_rad_s.unwrap_or(f64::NAN)
        ));
    }
    let segment = placement.segment();
    let hs_window_s = match settings.placement {
        Some(_) => settings.hs_window_s,
        None => GaitEventSettings::for_segment(segment).hs_window_s,
    };
    let settings = GaitEventSettings { segment, hs_window_s, ..*settings };
    let axis = sagittal_axis(&gyr_lp, dt_s, segment)
        .ok_or_else(|| format!("no walking found: the {} never turned faster than 1 rad/s", segment.name()))?;
    let (acc_f32, gyr_f32) = even.flat_f32();
    let orientations = module_orientations(&SampleSeries::new(&even.t_s, &acc_f32, &gyr_f32, &[])?)?;
    let mut signals = Signals { even: &even, gyr_lp, orientations, settings };
    let plus = signals.candidate(axis.axis_sensor, false)?;
    let minus = signals.candidate(-axis.axis_sensor, false)?;
    let mut votes = vec![("lobes", axis.lobe_balance)];
    votes.extend(compare(&plus, &minus, &signals.gyr_lp, dt_s, segment));
    let (take_plus, swing_direction) = weigh(&votes);
    let mut chosen = if take_plus { plus } else { minus };
    if placement_found && placement == Placement::Foot {
        placement = placement_on_foot(&chosen.up, &chosen.axis).0;
        // Found on the heel counter: its events with that placement's heel-strike rule.
        if placement == Placement::HeelCounter {
            signals.settings.impact_before_loading_turn = true;
        }
    }
    if segment == Segment::Foot {
        chosen = signals.candidate(chosen.axis, true)?;
    }
    let settings = signals.settings;

    let Candidate { axis: axis_sensor, swings, pitch_deg, up, pairs, trajectories } = chosen;
    let t = &even.t_s;
    // Heading change per stride from the module's yaw rate in the earth frame (any segment).
    let yaw_rate: Vec<f64> =
        (0..t.len()).map(|i| (signals.orientations[i] * Vector3::from(even.gyr_rad_s[i])).z).collect();
    let heading_change_deg = |from_s: f64, to_s: f64| {
        let (a, b) = (signals.index_at(from_s), signals.index_at(to_s));
        (a..b.min(t.len())).map(|i| yaw_rate[i]).sum::<f64>().to_degrees() * dt_s
    };
    let first_of_walk =
        |j: usize| j == 0 || swings[j].heel_strike_s - swings[j - 1].heel_strike_s > settings.max_stride_s;
    let last_of_walk = |j: usize| {
        j + 1 == swings.len() || swings[j + 1].heel_strike_s - swings[j].heel_strike_s > settings.max_stride_s
    };
    let swing_kinds = (0..swings.len())
        .map(|j| match (first_of_walk(j), last_of_walk(j)) {
            (true, true) => "single",
            (true, false) => "first",
            (false, true) => "last",
            _ => "walking",
        })
        .collect();
    let mut time_gaps =
        TimeGaps { gaps: even.gaps.clone(), repeated_time_stamps: even.repeated_time_stamps, strides_dropped: 0 };
    let mut strides = Vec::new();
    let mut not_heel_first = 0;
    let mut not_walking = 0;
    for (&(j, stance_pct, pitch_heel_strike_deg, pitch_toe_off_deg), trajectory) in pairs.iter().zip(&trajectories) {
        let (this, next) = (&swings[j], &swings[j + 1]);
        if settings.heel_first_contact && !(pitch_heel_strike_deg > 0.0 && pitch_toe_off_deg < 0.0) {
            not_heel_first += 1;
            continue;
        }
        if !(WALKING_STANCE_PCT.0..=WALKING_STANCE_PCT.1).contains(&stance_pct) {
            not_walking += 1;
            continue;
        }
        if even.crosses_unbridged_gap(this.heel_strike_s - 0.1, next.heel_strike_s + 0.1) {
            time_gaps.strides_dropped += 1;
            continue;
        }
        let stride_time_s = next.heel_strike_s - this.heel_strike_s;
        let heading = match trajectory {
            Some(tr) => tr.heading_change_deg,
            None => heading_change_deg(this.heel_strike_s, next.heel_strike_s),
        };
        strides.push(Stride {
            heel_strike_s: this.heel_strike_s,
            foot_flat_s: this.foot_flat_s,
            heel_off_s: this.heel_off_s,
            toe_off_s: next.toe_off_s,
            next_heel_strike_s: next.heel_strike_s,
            stride_time_s,
            cadence_steps_min: 120.0 / stride_time_s,
            stance_pct,
            swing_pct: 100.0 - stance_pct,
            pitch_heel_strike_deg,
            pitch_toe_off_deg,
            heel_strike_from_impact: this.impact,
            stride_length_m: trajectory.map(|tr| tr.length_m),
            speed_m_s: trajectory.map(|tr| tr.length_m / stride_time_s),
            max_height_m: trajectory.map(|tr| tr.max_height_m),
            heading_change_deg: heading,
            turn: heading.abs() > TURN_DEG,
            first: first_of_walk(j),
            last: last_of_walk(j + 1),
        });
    }
    let reason = strides.is_empty().then(|| {
        if swings.is_empty() {
            format!(
                "no swing found: the {} never turned by {}° at {} rad/s or more about its swing axis",
                segment.name(),
                settings.min_swing_deg,
                settings.min_swing_peak_rad_s
            )
        } else if pairs.is_empty() {
            format!(
                "{} swing(s) found, but no two heel strikes {}–{} s apart with a toe off between them",
                swings.len(),
                settings.min_stride_s,
                settings.max_stride_s
            )
        } else if not_heel_first + not_walking == pairs.len() && not_walking > 0 {
            format!(
                "{} stride(s) found, {not_heel_first} not landing toes up and leaving toes down, {not_walking} with a stance outside {}–{} % of the stride (not walking){}",
                pairs.len(),
                WALKING_STANCE_PCT.0,
                WALKING_STANCE_PCT.1,
                swing_direction.reason.as_ref().map_or(String::new(), |r| format!("; {r}"))
            )
        } else if not_heel_first == pairs.len() {
            format!(
                "{} stride(s) found, none landing toes up and leaving toes down (heel-first rule): toe walking (--toe-walking), or {}",
                pairs.len(),
                swing_direction.reason.clone().unwrap_or_else(|| "not walking".into())
            )
        } else {
            format!(
                "every stride spans a gap in the time stamps longer than {MAX_BRIDGED_GAP_S} s ({} dropped)",
                time_gaps.strides_dropped
            )
        }
    });
    // Steps count only the heel strikes of counted strides (and the last one's end).
    let mut heel_strikes: Vec<f64> = strides.iter().map(|s| s.heel_strike_s).collect();
    heel_strikes.extend(strides.last().map(|s| s.next_heel_strike_s));
    let activity = motor_activity(t, &even.acc_m_s2, &even.gyr_rad_s, &heel_strikes, &ActivitySettings::default());
    Ok(GaitAnalysis {
        segment,
        placement,
        placement_found,
        stance_least_rate_rad_s,
        rate_hz,
        sagittal_axis_sensor: axis_sensor,
        sagittal_share: axis.share,
        swing_direction,
        swings,
        swing_kinds,
        strides,
        reason,
        warnings,
        rejected_not_heel_first: not_heel_first,
        rejected_stance: not_walking,
        time_gaps,
        pitch_deg: even.recorded_index.iter().map(|&i| pitch_deg[i]).collect(),
        up_sensor: up,
        activity,
    })
}

/// Mean and standard deviation.
fn mean_sd(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let v: Vec<f64> = values.collect();
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len().max(2) - 1) as f64;
    (mean, var.sqrt())
}

fn opt(v: Option<f64>) -> Json {
    v.map_or(Json::Null, Json::Num)
}

impl Stride {
    pub fn to_json(&self) -> Json {
        Json::Obj(vec![
            ("heel_strike_s".into(), Json::Num(self.heel_strike_s)),
            ("foot_flat_s".into(), opt(self.foot_flat_s)),
            ("heel_off_s".into(), opt(self.heel_off_s)),
            ("toe_off_s".into(), Json::Num(self.toe_off_s)),
            ("next_heel_strike_s".into(), Json::Num(self.next_heel_strike_s)),
            ("stride_time_s".into(), Json::Num(self.stride_time_s)),
            ("cadence_steps_min".into(), Json::Num(self.cadence_steps_min)),
            ("stance_pct".into(), Json::Num(self.stance_pct)),
            ("swing_pct".into(), Json::Num(self.swing_pct)),
            ("pitch_heel_strike_deg".into(), Json::Num(self.pitch_heel_strike_deg)),
            ("pitch_toe_off_deg".into(), Json::Num(self.pitch_toe_off_deg)),
            ("heel_strike_from_impact".into(), Json::Bool(self.heel_strike_from_impact)),
            ("stride_length_m".into(), opt(self.stride_length_m)),
            ("speed_m_s".into(), opt(self.speed_m_s)),
            ("max_height_m".into(), opt(self.max_height_m)),
            ("heading_change_deg".into(), Json::Num(self.heading_change_deg)),
            ("turn".into(), Json::Bool(self.turn)),
            ("first".into(), Json::Bool(self.first)),
            ("last".into(), Json::Bool(self.last)),
        ])
    }
}

impl GaitAnalysis {
    /// The strides of straight walking (not in a turn): what the summary describes.
    pub fn straight_strides(&self) -> impl Iterator<Item = &Stride> {
        self.strides.iter().filter(|s| !s.turn)
    }

    /// The report: strides (or the reason there are none), then the summary (means and SDs over
    /// the strides of straight walking), swings, placement, direction, time gaps and activity.
    pub fn to_json(&self) -> Json {
        let stat = |f: &dyn Fn(&Stride) -> Option<f64>| {
            let (m, sd) = mean_sd(self.straight_strides().filter_map(f));
            Json::Obj(vec![("mean".into(), Json::Num(m)), ("sd".into(), Json::Num(sd))])
        };
        let a = &self.activity;
        let g = &self.time_gaps;
        let longest = g.gaps.iter().max_by(|a, b| (a.to_s - a.from_s).total_cmp(&(b.to_s - b.from_s)));
        Json::Obj(vec![
            ("segment".into(), Json::Str(self.segment.name().into())),
            ("placement".into(), Json::Str(self.placement.name().into())),
            ("placement_source".into(), Json::Str(if self.placement_found { "found" } else { "given" }.into())),
            ("stance_least_rate_rad_s".into(), opt(self.stance_least_rate_rad_s)),
            ("strides".into(), Json::Arr(self.strides.iter().map(Stride::to_json).collect())),
            ("reason".into(), self.reason.clone().map_or(Json::Null, Json::Str)),
            ("warnings".into(), Json::Arr(self.warnings.iter().cloned().map(Json::Str).collect())),
            (
                "strides_rejected".into(),
                Json::Obj(vec![
                    ("not_heel_first".into(), Json::Num(self.rejected_not_heel_first as f64)),
                    ("stance_not_walking".into(), Json::Num(self.rejected_stance as f64)),
                ]),
            ),
            ("stride_count".into(), Json::Num(self.strides.len() as f64)),
            ("straight_stride_count".into(), Json::Num(self.straight_strides().count() as f64)),
            ("turn_stride_count".into(), Json::Num(self.strides.iter().filter(|s| s.turn).count() as f64)),
            ("stride_time_s".into(), stat(&|s| Some(s.stride_time_s))),
            ("cadence_steps_min".into(), stat(&|s| Some(s.cadence_steps_min))),
            ("stance_pct".into(), stat(&|s| Some(s.stance_pct))),
            ("swing_pct".into(), stat(&|s| Some(s.swing_pct))),
            ("pitch_heel_strike_deg".into(), stat(&|s| Some(s.pitch_heel_strike_deg))),
            ("pitch_toe_off_deg".into(), stat(&|s| Some(s.pitch_toe_off_deg))),
            ("stride_length_m".into(), stat(&|s| s.stride_length_m)),
            ("speed_m_s".into(), stat(&|s| s.speed_m_s)),
            ("max_height_m".into(), stat(&|s| s.max_height_m)),
            (
                "swings".into(),
                Json::Arr(
                    self.swings
                        .iter()
                        .zip(&self.swing_kinds)
                        .map(|(w, kind)| {
                            Json::Obj(vec![
                                ("toe_off_s".into(), Json::Num(w.toe_off_s)),
                                ("heel_strike_s".into(), Json::Num(w.heel_strike_s)),
                                ("heel_strike_from_impact".into(), Json::Bool(w.impact)),
                                ("turn_deg".into(), Json::Num(w.turn_deg)),
                                ("kind".into(), Json::Str((*kind).into())),
                                ("from_displacement".into(), Json::Bool(w.from_displacement)),
                            ])
                        })
                        .collect(),
                ),
            ),
            ("swing_direction".into(), self.swing_direction.to_json()),
            (
                "time_gaps".into(),
                Json::Obj(vec![
                    ("count".into(), Json::Num(g.gaps.len() as f64)),
                    ("longest_s".into(), longest.map_or(Json::Num(0.0), |x| Json::Num(x.to_s - x.from_s))),
                    ("longest_missing_samples".into(), Json::Num(longest.map_or(0, |x| x.missing_samples) as f64)),
                    ("unbridged".into(), Json::Num(g.gaps.iter().filter(|x| !x.bridged).count() as f64)),
                    ("max_bridged_s".into(), Json::Num(MAX_BRIDGED_GAP_S)),
                    ("repeated_time_stamps".into(), Json::Num(g.repeated_time_stamps as f64)),
                    ("strides_dropped".into(), Json::Num(g.strides_dropped as f64)),
                ]),
            ),
            ("rate_hz".into(), Json::Num(self.rate_hz)),
            ("sagittal_axis_sensor".into(), Json::nums(self.sagittal_axis_sensor.as_slice())),
            ("sagittal_share".into(), Json::Num(self.sagittal_share)),
            ("up_sensor".into(), Json::nums(self.up_sensor.as_slice())),
            (
                "activity".into(),
                Json::Obj(vec![
                    ("active_time_s".into(), Json::Num(a.active_time_s)),
                    ("steps".into(), Json::Num(a.steps as f64)),
                    ("mean_intensity_m_s2".into(), Json::Num(a.mean_intensity_m_s2)),
                    (
                        "epochs".into(),
                        Json::Arr(
                            a.epochs
                                .iter()
                                .map(|e| {
                                    Json::Obj(vec![
                                        ("start_s".into(), Json::Num(e.start_s)),
                                        ("intensity_m_s2".into(), Json::Num(e.intensity_m_s2)),
                                        ("mean_rate_rad_s".into(), Json::Num(e.mean_rate_rad_s)),
                                        ("active".into(), Json::Bool(e.active)),
                                        ("steps".into(), Json::Num(e.steps as f64)),
                                    ])
                                })
                                .collect(),
                        ),
                    ),
                ]),
            ),
        ])
    }
}
