//! One module's file, read for an analysis that takes a single module's samples (the gait and
//! limb CLIs, the Python package): a module log holding one module, any file an importer reads
//! (`log::import`), or CSV in the BROAD layout; and the checks every analysis needs (3 values
//! per sample, all finite, time increasing, enough samples), with messages that name the file.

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

/// A module's file as the CLIs read it: a module log holding one module (its time from its
/// first sample), or CSV in the BROAD layout (its `t_s` as written: one clock for the three).
pub fn read_module_file(name: &str, bytes: &[u8]) -> Result<ModuleSamples, String> {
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
    check_module_samples(name, &m)?;
    Ok(m)
}

/// Data rows (from 1 after the header) whose values are not all finite.
fn rows_with_missing_values(m: &ModuleSamples) -> Vec<usize> {
    (0..m.t_s.len())
        .filter(|&i| {
            let mag = if m.mag_ut.is_empty() { &[][..] } else { &m.mag_ut[3 * i..3 * i + 3] };
            !(m.t_s[i].is_finite()
                && m.acc_m_s2[3 * i..3 * i + 3]
                    .iter()
                    .chain(&m.gyr_rad_s[3 * i..3 * i + 3])
                    .chain(mag)
                    .all(|v| v.is_finite()))
        })
        .map(|i| i + 1)
        .collect()
}

/// What a module's samples must be for the analysis: 3 values per sample of each sensor, all
/// finite, time increasing, at least 100 samples; the message names the module (and the row).
pub fn check_module_samples(name: &str, m: &ModuleSamples) -> Result<(), String> {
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
            "{name}: {} of {} data rows have NaN or empty values (data rows {}{more}, counted from 1 after the header)",
            bad.len(),
            n,
            shown.join(", ")
        ));
    }
    if let Some(i) = (1..n).find(|&i| m.t_s[i] <= m.t_s[i - 1]) {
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
