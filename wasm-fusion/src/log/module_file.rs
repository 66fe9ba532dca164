//! One module's file, read for an analysis that takes a single module's samples (the gait and
//! limb CLIs, the Python package): a module log holding one module, any file an importer reads
//! (`log::import`), or CSV in the BROAD layout; and the checks every analysis needs (3 values
//! per sample, finite (the magnetometer may say "no reading" with NaN), time increasing, enough samples), with messages that name the file.

use super::{broad_csv, recording, sd_log};

/// One module's samples in physical units, on its own time axis (a limb's three files share one
/// clock).
#[derive(Clone, Debug, Default)]
pub struct ModuleSamples {
    pub t_s: Vec<f64>,
    pub acc_m_s2: Vec<f32>,
    pub gyr_rad_s: Vec<f32>,
    /// Empty without magnetometer.
    pub mag_ut: Vec<f32>,
}

/// What an analysis takes of a module's time stamps: each later than the one before, or also
/// equal to it (a wireless module's repeated packet).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimeStamps {
    /// Strictly increasing: the limb analysis interpolates between samples.
    Increasing,
    /// Repeats allowed: the gait analysis's time base leaves them out and reports how many
    /// (`body::gait_time_base`).
    RepeatsAllowed,
}

/// A module's file as the CLIs read it: a module log holding one module (its time from its
/// first sample), or CSV in the BROAD layout (its `t_s` as written: one clock for the three).
pub fn read_module_file(name: &str, bytes: &[u8], time: TimeStamps) -> Result<ModuleSamples, String> {
    // BROAD-layout CSV keeps its t_s (one clock for the three files); logs and other tools'
    // files (log::import) count from their first sample.
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]);
    let broad = head.lines().next().is_some_and(|h| h.split(',').any(|c| c.trim() == "t_s"));
    let m = if sd_log::looks_like_log(bytes) || !broad {
        let rec = recording::open(bytes).map_err(|e| format!("{name}: {e}"))?;
        let [module] = <[_; 1]>::try_from(rec.modules)
            .map_err(|v: Vec<_>| format!("{name}: the file holds {} modules; give one file per segment", v.len()))?;
        let s = module.samples;
        ModuleSamples { t_s: s.t_s, acc_m_s2: s.acc_m_s2, gyr_rad_s: s.gyr_rad_s, mag_ut: s.mag }
    } else {
        let text = std::str::from_utf8(bytes).map_err(|_| format!("{name}: neither a module log nor CSV text"))?;
        let csv = broad_csv::parse(text).map_err(|e| format!("{name}: {e}"))?;
        ModuleSamples { t_s: csv.t_s, acc_m_s2: csv.acc_m_s2, gyr_rad_s: csv.gyr_rad_s, mag_ut: csv.mag_ut }
    };
    check_module_samples(name, &m, time)?;
    Ok(m)
}

/// Data rows (from 1 after the header) whose time, accelerometer or gyroscope values are not all
/// finite. The magnetometer is not checked: NaN there means "no reading" (a module whose
/// magnetometer lags or skips samples), which every filter takes as such (`filters::sample_guard`).
fn rows_with_missing_values(m: &ModuleSamples) -> Vec<usize> {
    (0..m.t_s.len())
        .filter(|&i| {
            !(m.t_s[i].is_finite()
                && m.acc_m_s2[3 * i..3 * i + 3].iter().chain(&m.gyr_rad_s[3 * i..3 * i + 3]).all(|v| v.is_finite()))
        })
        .map(|i| i + 1)
        .collect()
}

/// What a module's samples must be for the analysis: 3 values per sample of each sensor, time,
/// accelerometer and gyroscope finite (the magnetometer may have NaN: no reading), time
/// increasing as `time` says, at least 100 samples; the message names the module (and the row).
pub fn check_module_samples(name: &str, m: &ModuleSamples, time: TimeStamps) -> Result<(), String> {
    let n = m.t_s.len();
    if m.acc_m_s2.len() != 3 * n || m.gyr_rad_s.len() != 3 * n || !(m.mag_ut.is_empty() || m.mag_ut.len() == 3 * n) {
        return Err(format!(
            "{name}: {n} times but {} accelerometer, {} gyroscope and {} magnetometer values (need 3 per sample; no magnetometer: none)",
            m.acc_m_s2.len(),
            m.gyr_rad_s.len(),
            m.mag_ut.len()
        ));
    }
    let bad = rows_with_missing_values(m);
    if !bad.is_empty() {
        let shown: Vec<String> = bad.iter().take(10).map(usize::to_string).collect();
        let more = if bad.len() > 10 { format!(" and {} more", bad.len() - 10) } else { String::new() };
        return Err(format!(
            "{name}: {} of {} data rows have NaN or empty time, accelerometer or gyroscope values (data rows {}{more}, counted from 1 after the header)",
            bad.len(),
            n,
            shown.join(", ")
        ));
    }
    let out_of_order = |i: usize| match time {
        TimeStamps::Increasing => m.t_s[i] <= m.t_s[i - 1],
        TimeStamps::RepeatsAllowed => m.t_s[i] < m.t_s[i - 1],
    };
    if let Some(i) = (1..n).find(|&i| out_of_order(i)) {
        return Err(format!(
            "{name}: time does not increase at data row {} ({} s after {} s)",
            i + 1,
            m.t_s[i],
            m.t_s[i - 1]
        ));
    }
    if n < 100 {
        return Err(format!("{name}: only {n} samples"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn still_module(n: usize) -> ModuleSamples {
        ModuleSamples {
            t_s: (0..n).map(|i| i as f64 * 0.01).collect(),
            acc_m_s2: [0.0, 0.0, 9.81].repeat(n),
            gyr_rad_s: vec![0.0; 3 * n],
            mag_ut: [20.0, 0.0, -40.0].repeat(n),
        }
    }

    #[test]
    fn a_magnetometer_without_a_reading_is_accepted_a_missing_gyroscope_value_is_not() {
        let mut m = still_module(200);
        m.mag_ut[3 * 50..3 * 53].fill(f32::NAN);
        check_module_samples("shank.csv", &m, TimeStamps::Increasing).expect("NaN magnetometer = no reading");
        m.gyr_rad_s[3 * 120 + 1] = f32::NAN;
        let e = check_module_samples("shank.csv", &m, TimeStamps::Increasing).unwrap_err();
        assert!(e.contains("shank.csv: 1 of 200 data rows") && e.contains("data rows 121,"), "{e}");
    }

    #[test]
    fn a_repeated_time_stamp_is_refused_only_where_the_analysis_cannot_take_it() {
        let mut m = still_module(200);
        m.t_s[101] = m.t_s[100];
        check_module_samples("foot.csv", &m, TimeStamps::RepeatsAllowed).expect("the gait's time base leaves it out");
        let e = check_module_samples("foot.csv", &m, TimeStamps::Increasing).unwrap_err();
        assert!(e.contains("time does not increase at data row 102"), "{e}");
        m.t_s[101] = m.t_s[100] - 0.01;
        let e = check_module_samples("foot.csv", &m, TimeStamps::RepeatsAllowed).unwrap_err();
        assert!(e.contains("time does not increase at data row 102"), "{e}");
    }
}
