//! Gait-event accuracy on simulated walking: simulate, analyse, match detected strides to the
//! true ones by heel strike (within 150 ms), and collect the timing errors. Used by the tests
//! (which assert the targets) and by `body_accuracy` (which prints the figures).

use super::walking_simulation::{simulate_walk, SimulatedWalk, WalkSimSettings};
use crate::body::gait_analysis::{analyse_gait, GaitAnalysis};
use crate::body::gait_events::{GaitEventSettings, Segment};
use crate::filters::SampleSeries;

/// Signed errors (detected − true) of each matched stride, ms for times, degrees for pitch.
#[derive(Clone, Debug, Default)]
pub struct GaitAccuracy {
    pub true_strides: usize,
    pub detected_strides: usize,
    pub missed: usize,
    pub spurious: usize,
    pub heel_strike_ms: Vec<f64>,
    pub toe_off_ms: Vec<f64>,
    pub foot_flat_ms: Vec<f64>,
    pub heel_off_ms: Vec<f64>,
    pub pitch_heel_strike_deg: Vec<f64>,
    pub pitch_toe_off_deg: Vec<f64>,
}

/// Median of absolute values (NaN for none).
pub fn median_abs(v: &[f64]) -> f64 {
    let mut a: Vec<f64> = v.iter().map(|x| x.abs()).collect();
    if a.is_empty() {
        return f64::NAN;
    }
    a.sort_by(f64::total_cmp);
    let m = a.len() / 2;
    if a.len() % 2 == 1 {
        a[m]
    } else {
        0.5 * (a[m - 1] + a[m])
    }
}

/// Analyse a simulated walk as a module on `segment`.
pub fn analyse_simulated(sim: &SimulatedWalk, segment: Segment) -> Result<GaitAnalysis, String> {
    let series = SampleSeries::new(&sim.t_s, &sim.acc_m_s2, &sim.gyr_rad_s, &[])?;
    analyse_gait(&series, &GaitEventSettings::for_segment(segment))
}

pub fn compare(sim: &SimulatedWalk, found: &GaitAnalysis) -> GaitAccuracy {
    let mut acc =
        GaitAccuracy { true_strides: sim.strides.len(), detected_strides: found.strides.len(), ..Default::default() };
    let mut used = vec![false; found.strides.len()];
    for truth in &sim.strides {
        let best = (0..found.strides.len()).filter(|&j| !used[j]).min_by(|&a, &b| {
            (found.strides[a].heel_strike_s - truth.heel_strike_s)
                .abs()
                .total_cmp(&(found.strides[b].heel_strike_s - truth.heel_strike_s).abs())
        });
        let Some(j) = best.filter(|&j| (found.strides[j].heel_strike_s - truth.heel_strike_s).abs() < 0.15) else {
            acc.missed += 1;
            continue;
        };
        used[j] = true;
        let d = &found.strides[j];
        acc.heel_strike_ms.push(1000.0 * (d.heel_strike_s - truth.heel_strike_s));
        acc.toe_off_ms.push(1000.0 * (d.toe_off_s - truth.toe_off_s));
        if let (Some(ff), Some(ho), Some(true_ff), Some(true_ho)) =
            (d.foot_flat_s, d.heel_off_s, truth.foot_flat_s, truth.heel_off_s)
        {
            acc.foot_flat_ms.push(1000.0 * (ff - true_ff));
            acc.heel_off_ms.push(1000.0 * (ho - true_ho));
        }
        acc.pitch_heel_strike_deg.push(d.pitch_heel_strike_deg - truth.pitch_heel_strike_deg);
        acc.pitch_toe_off_deg.push(d.pitch_toe_off_deg - truth.pitch_toe_off_deg);
    }
    acc.spurious = used.iter().filter(|u| !**u).count();
    acc
}

pub fn gait_accuracy(settings: &WalkSimSettings) -> Result<GaitAccuracy, String> {
    let sim = simulate_walk(settings);
    Ok(compare(&sim, &analyse_simulated(&sim, settings.segment)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::foot_placement::Placement;
    use crate::testkit::walking_simulation::WalkingSpeed;

    /// One line of figures (a shank has no foot flat / heel off, and its angle is its inclination).
    fn summary(label: &str, a: &GaitAccuracy, segment: Segment) -> String {
        let flat = match segment {
            Segment::Foot => format!(" FF {:.1} HO {:.1}", median_abs(&a.foot_flat_ms), median_abs(&a.heel_off_ms)),
            Segment::Shank => String::new(),
        };
        let angle = if segment == Segment::Shank { "inclination" } else { "pitch" };
        format!(
            "{label}: {}/{} strides, missed {}, spurious {}; median |error| ms HS {:.1} TO {:.1}{flat}; {angle} HS {:.1}° TO {:.1}°",
            a.detected_strides,
            a.true_strides,
            a.missed,
            a.spurious,
            median_abs(&a.heel_strike_ms),
            median_abs(&a.toe_off_ms),
            median_abs(&a.pitch_heel_strike_deg),
            median_abs(&a.pitch_toe_off_deg)
        )
    }

    #[test]
    fn body_gait_events_within_20_ms_at_every_rate_speed_and_mounting() {
        let mut seed = 100;
        for rate in [50.0, 100.0, 128.0, 200.0, 400.0] {
            for speed in [WalkingSpeed::Slow, WalkingSpeed::Normal, WalkingSpeed::Fast] {
                seed += 1;
                let a = gait_accuracy(&WalkSimSettings::new(rate, speed, seed)).unwrap();
                let line = summary(&format!("{rate} Hz {speed:?}"), &a, Segment::Foot);
                println!("{line}");
                assert_eq!((a.missed, a.spurious), (0, 0), "{line}");
                for (name, e) in
                    [("HS", &a.heel_strike_ms), ("TO", &a.toe_off_ms), ("FF", &a.foot_flat_ms), ("HO", &a.heel_off_ms)]
                {
                    assert!(e.len() == a.true_strides && median_abs(e) <= 20.0, "{name}: {line}");
                }
                assert!(median_abs(&a.pitch_heel_strike_deg) < 3.0 && median_abs(&a.pitch_toe_off_deg) < 3.0, "{line}");
            }
        }
    }

    #[test]
    fn body_shank_gait_events_within_20_ms_at_every_rate_speed_and_mounting() {
        let mut seed = 300;
        for rate in [50.0, 100.0, 128.0, 200.0, 400.0] {
            for speed in [WalkingSpeed::Slow, WalkingSpeed::Normal, WalkingSpeed::Fast] {
                seed += 1;
                let sim = simulate_walk(&WalkSimSettings {
                    segment: Segment::Shank,
                    ..WalkSimSettings::new(rate, speed, seed)
                });
                let found = analyse_simulated(&sim, Segment::Shank).unwrap();
                let a = compare(&sim, &found);
                let line = summary(&format!("shank {rate} Hz {speed:?}"), &a, Segment::Shank);
                println!("{line}");
                assert_eq!((a.missed, a.spurious), (0, 0), "{line}");
                for (name, e) in [("HS", &a.heel_strike_ms), ("TO", &a.toe_off_ms)] {
                    assert!(e.len() == a.true_strides && median_abs(e) <= 20.0, "{name}: {line}");
                }
                // Not observable from a shank: reported absent, not invented.
                assert!(found.strides.iter().all(|s| s.foot_flat_s.is_none() && s.heel_off_s.is_none()), "{line}");
                assert!(median_abs(&a.pitch_heel_strike_deg) < 3.0 && median_abs(&a.pitch_toe_off_deg) < 3.0, "{line}");
            }
        }
    }

    #[test]
    fn body_shank_walk_analysed_as_a_foot_invents_no_flat_phase_and_is_warned_about() {
        // Given the wrong segment, the foot's rules on a shank recording still find its swings
        // (the swing direction is weighed from several cues, not the lobes alone), but there is
        // no flat phase to time foot flat and heel off by, and the report says the module never
        // stood still: the shank's own rules are the ones that hold (heel strike < 5 ms).
        let sim = simulate_walk(&WalkSimSettings {
            segment: Segment::Shank,
            ..WalkSimSettings::new(100.0, WalkingSpeed::Normal, 77)
        });
        let shank = compare(&sim, &analyse_simulated(&sim, Segment::Shank).unwrap());
        let as_foot = analyse_simulated(&sim, Segment::Foot).unwrap();
        assert!(median_abs(&shank.heel_strike_ms) < 5.0, "{:?}", shank.heel_strike_ms);
        assert_eq!((shank.missed, shank.spurious), (0, 0));
        assert_eq!(as_foot.to_json().get("segment").and_then(|v| v.as_str()), Some("foot"));
        let a = compare(&sim, &as_foot);
        println!(
            "shank as foot: {}/{} strides, missed {} spurious {}, HS {:.1} ms TO {:.1} ms, foot flats {}, warnings {:?}",
            a.detected_strides,
            a.true_strides,
            a.missed,
            a.spurious,
            median_abs(&a.heel_strike_ms),
            median_abs(&a.toe_off_ms),
            a.foot_flat_ms.len(),
            as_foot.warnings
        );
        assert!(as_foot.strides.iter().all(|s| s.foot_flat_s.is_none() && s.heel_off_s.is_none()), "no flat phase");
        assert!(as_foot.warnings.iter().any(|w| w.contains("never stood still")), "{:?}", as_foot.warnings);
    }

    #[test]
    fn body_a_shank_is_never_assumed_and_one_analysed_as_a_foot_is_warned_about() {
        // No placement given: a foot (any mounting) is taken, with no warning; a shank module is
        // analysed as a foot too, but its stances never stand still and the report says so.
        let mut seed = 500;
        let mut shank_warned = 0;
        for segment in [Segment::Foot, Segment::Shank] {
            for rate in [50.0, 100.0, 200.0] {
                for speed in [WalkingSpeed::Slow, WalkingSpeed::Normal, WalkingSpeed::Fast] {
                    seed += 1;
                    let sim = simulate_walk(&WalkSimSettings { segment, ..WalkSimSettings::new(rate, speed, seed) });
                    let series = SampleSeries::new(&sim.t_s, &sim.acc_m_s2, &sim.gyr_rad_s, &[]).unwrap();
                    let a = analyse_gait(&series, &GaitEventSettings::default()).unwrap();
                    let least = a.stance_least_rate_rad_s.unwrap();
                    println!("{segment:?} {rate} Hz {speed:?}: least stance rate {least:.3} rad/s, {:?}", a.warnings);
                    assert!(a.placement_found && a.segment == Segment::Foot && a.placement != Placement::Shank);
                    match segment {
                        Segment::Foot => {
                            assert!(a.warnings.is_empty() && least < 0.1, "{rate} Hz {speed:?}: {:?}", a.warnings)
                        }
                        Segment::Shank => shank_warned += usize::from(a.warnings.iter().any(|w| w.contains("shank"))),
                    }
                }
            }
        }
        assert!(shank_warned >= 6, "{shank_warned} of 9 shank walks warned about");
    }

    #[test]
    fn body_heel_counter_forefoot_slap_is_not_the_heel_strike() {
        // Simulated: a forefoot slap 48 ms after contact, three times the heel's impact, as a
        // module on the back of the shoe sees it. The heel counter's rule (impact before the
        // loading response's fastest toes-down turn) times the heel's contact on every stride; the
        // rule of the other placements takes the slap on some, late by about those 48 ms.
        let (mut seed, mut slap_taken) = (700, 0);
        for (rate, speed) in [(100.0, WalkingSpeed::Normal), (200.0, WalkingSpeed::Fast), (370.0, WalkingSpeed::Slow)] {
            seed += 1;
            let sim =
                simulate_walk(&WalkSimSettings { forefoot_slap_m_s2: 75.0, ..WalkSimSettings::new(rate, speed, seed) });
            let series = SampleSeries::new(&sim.t_s, &sim.acc_m_s2, &sim.gyr_rad_s, &[]).unwrap();
            let run =
                |p: Placement| compare(&sim, &analyse_gait(&series, &GaitEventSettings::for_placement(p)).unwrap());
            let (heel, instep) = (run(Placement::HeelCounter), run(Placement::Instep));
            let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
            println!(
                "{rate} Hz {speed:?}: heel counter HS {:.1} ms (mean {:+.1}), instep rule HS {:.1} ms (mean {:+.1})",
                median_abs(&heel.heel_strike_ms),
                mean(&heel.heel_strike_ms),
                median_abs(&instep.heel_strike_ms),
                mean(&instep.heel_strike_ms)
            );
            assert_eq!((heel.missed, heel.spurious), (0, 0), "{rate} Hz {speed:?}");
            assert!(median_abs(&heel.heel_strike_ms) <= 20.0 && mean(&heel.heel_strike_ms).abs() <= 10.0, "{heel:?}");
            assert!(heel.heel_strike_ms.iter().all(|e| e.abs() < 20.0), "no slap taken: {heel:?}");
            slap_taken += instep.heel_strike_ms.iter().filter(|&&e| e > 30.0).count();
        }
        assert!(slap_taken >= 3, "the other placements' rule takes the slap on some strides: {slap_taken}");
    }

    #[test]
    fn body_shank_without_impacts_falls_back_to_the_rate_minimum() {
        // Impacts too soft to count: Salarian's heel strike, the rate minimum after the swing,
        // which lags contact (by 20–30 ms in the model).
        let sim = simulate_walk(&WalkSimSettings {
            segment: Segment::Shank,
            ..WalkSimSettings::new(100.0, WalkingSpeed::Normal, 19)
        });
        let series = SampleSeries::new(&sim.t_s, &sim.acc_m_s2, &sim.gyr_rad_s, &[]).unwrap();
        let found = analyse_gait(
            &series,
            &GaitEventSettings { min_impact_m_s2: 1e3, ..GaitEventSettings::for_segment(Segment::Shank) },
        )
        .unwrap();
        assert!(found.strides.iter().all(|s| !s.heel_strike_from_impact));
        let a = compare(&sim, &found);
        assert_eq!((a.missed, a.spurious), (0, 0));
        println!(
            "shank without impacts: heel strike {:.1} ms median, {:.1}…{:.1} ms",
            median_abs(&a.heel_strike_ms),
            a.heel_strike_ms.iter().cloned().fold(f64::MAX, f64::min),
            a.heel_strike_ms.iter().cloned().fold(f64::MIN, f64::max)
        );
        assert!(a.heel_strike_ms.iter().all(|e| *e > 5.0 && *e < 45.0), "{:?}", a.heel_strike_ms);
    }

    #[test]
    fn body_gait_without_impacts_falls_back_to_the_pitch_maximum() {
        // Impacts too soft to count: the heel strike is timed by the pitch maximum.
        let sim = simulate_walk(&WalkSimSettings::new(100.0, WalkingSpeed::Normal, 9));
        let series = SampleSeries::new(&sim.t_s, &sim.acc_m_s2, &sim.gyr_rad_s, &[]).unwrap();
        let found = analyse_gait(&series, &GaitEventSettings { min_impact_m_s2: 1e3, ..Default::default() }).unwrap();
        assert!(found.strides.iter().all(|s| !s.heel_strike_from_impact));
        let a = compare(&sim, &found);
        assert_eq!((a.missed, a.spurious), (0, 0));
        // The pitch maximum comes 20 ms before contact in the model.
        assert!(median_abs(&a.heel_strike_ms) <= 30.0, "{:?}", a.heel_strike_ms);
    }

    #[test]
    fn body_leg_swings_without_walking_are_not_strides() {
        // The foot module of the simulated leg (hip, knee and ankle flexions, free leg movement):
        // swing-like lobes, but the foot never lands toes up and leaves toes down.
        use crate::body::segment_chain::{Limb, Side};
        use crate::testkit::limb_simulation::{simulate_limb, LimbSimSettings};
        let sim = simulate_limb(&LimbSimSettings::new(Limb::Lower, Side::Right, 100.0, 21));
        // The foot module, and the shank module analysed as a shank.
        for (k, segment) in [(2, Segment::Foot), (1, Segment::Shank)] {
            let m = &sim.modules[k];
            let series = SampleSeries::new(&sim.t_s, &m.acc_m_s2, &m.gyr_rad_s, &[]).unwrap();
            let found = analyse_gait(&series, &GaitEventSettings::for_segment(segment)).unwrap();
            assert!(!found.swings.is_empty(), "{segment:?}: the leg swings look like swings");
            assert_eq!(found.strides.len(), 0, "{segment:?}: {:?}", found.strides);
            // They make stride candidates, which the rules reject (counted, with the reason).
            assert!(found.rejected_not_heel_first + found.rejected_stance > 0, "{segment:?}");
            assert!(found.reason.is_some(), "{segment:?}");
            // Without the heel-first rule (toe walking allowed) they count, or are rejected only by
            // the stance no walking has.
            let any = analyse_gait(
                &series,
                &GaitEventSettings { heel_first_contact: false, ..GaitEventSettings::for_segment(segment) },
            )
            .unwrap();
            assert_eq!(any.rejected_not_heel_first, 0);
            assert!(any.strides.len() + any.rejected_stance > 0, "{segment:?}");
        }
    }

    #[test]
    fn body_standing_still_has_no_strides() {
        let n = 1000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let acc: Vec<f32> = (0..n).flat_map(|_| [0.1, 0.2, 9.8]).collect();
        let gyr: Vec<f32> = (0..n).flat_map(|i| [0.002 * ((i % 7) as f32 - 3.0), 0.0, 0.001]).collect();
        let series = SampleSeries::new(&t, &acc, &gyr, &[]).unwrap();
        let e = analyse_gait(&series, &GaitEventSettings::default()).unwrap_err();
        assert!(e.contains("no walking"), "{e}");
    }
}
