//! Sensor Logger's (Kelvin Choi's phone app) CSV export: one file per sensor, each
//! `time,seconds_elapsed,z,y,x` (`time` in ns since the epoch; `Accelerometer.csv` without
//! gravity, `Gravity.csv` the gravity part, `TotalAcceleration.csv` both, m/s²; `Gyroscope.csv`
//! rad/s; `Magnetometer.csv` µT), beside files of other sensors (`Location.csv`,
//! `Orientation.csv`, …, all `time,seconds_elapsed,…`) and `Metadata.csv`. The file's name says
//! which sensor it holds, so a file is read alone into an [`ExportFile`] and the files of one
//! export are [`join`]ed once all are in (the app, the CLIs and Python open them together): total
//! acceleration (else accelerometer + gravity) and gyroscope, the magnetometer when given, on
//! the accelerometer's time axis (the others' nearest samples). A file alone gets an error
//! naming the files it needs.

use super::text_table::TextTable;
use super::ImportedModule;
use crate::log::physical_units::MagUnit;

pub const NAME: &str = "Sensor Logger CSV";

/// A sensor file (`time,seconds_elapsed,z,y,x`).
pub fn detect(t: &TextTable) -> bool {
    is_export_table(t) && ["x", "y", "z"].iter().all(|a| t.column(a).is_some())
}

/// Any file of an export: a sensor's (`time,seconds_elapsed,…`) or `Metadata.csv`.
pub fn is_export_table(t: &TextTable) -> bool {
    let h: Vec<&str> = t.header.iter().map(String::as_str).collect();
    let sensor = h.len() >= 3 && h[0] == "time" && h[1] == "seconds_elapsed";
    let metadata = h.first() == Some(&"version") && h.contains(&"device name") && h.contains(&"recording epoch time");
    sensor || metadata
}

/// One sensor file: seconds_elapsed and x, y, z per sample.
pub fn read_sensor(t: &TextTable) -> Result<(Vec<f64>, Vec<f32>), String> {
    let cols = [t.need("seconds_elapsed", NAME)?, t.need("x", NAME)?, t.need("y", NAME)?, t.need("z", NAME)?];
    let (mut time, mut xyz) = (Vec::new(), Vec::new());
    t.read_rows(&cols, |v| {
        time.push(v[0]);
        xyz.extend(v[1..4].iter().map(|&x| x as f32));
    })?;
    Ok((time, xyz))
}

/// One file of an export as read, before its name is known (the reader names it later).
#[derive(Clone, Debug, Default)]
pub struct ExportFile {
    /// The file's name (a path in a folder), set by `Recording::set_file_name`.
    pub file_name: String,
    /// seconds_elapsed and x, y, z per sample; both empty for a file without x, y, z
    /// (`Location.csv`, `Orientation.csv`, `Metadata.csv`, …: not used).
    pub t_s: Vec<f64>,
    pub xyz: Vec<f32>,
}

/// Read any file of an export (see [`is_export_table`]).
pub fn read_export_file(t: &TextTable) -> Result<ExportFile, String> {
    if !detect(t) {
        return Ok(ExportFile::default());
    }
    let (t_s, xyz) = read_sensor(t)?;
    if t_s.is_empty() {
        return Err(format!("{NAME}: the file has a header but no samples"));
    }
    Ok(ExportFile { file_name: String::new(), t_s, xyz })
}

/// The sensors of an export the fusion uses, by the name Sensor Logger gives their files.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Sensor {
    TotalAcceleration,
    Accelerometer,
    Gravity,
    Gyroscope,
    Magnetometer,
}

const SENSOR_FILES: [(&str, Sensor); 5] = [
    ("TotalAcceleration", Sensor::TotalAcceleration),
    ("Accelerometer", Sensor::Accelerometer),
    ("Gravity", Sensor::Gravity),
    ("Gyroscope", Sensor::Gyroscope),
    ("Magnetometer", Sensor::Magnetometer),
];

/// The export a file belongs to (its name without the sensor's: `walk/Gyroscope.csv` → `walk/`,
/// `left-Gyroscope.csv` → `left-`) and its sensor, when its name ends in one of [`SENSOR_FILES`]
/// (any case; `GyroscopeUncalibrated.csv` is not `Gyroscope`).
fn sensor_of_file(file_name: &str) -> Option<(&str, Sensor)> {
    let stem = file_name.strip_suffix(".gz").unwrap_or(file_name);
    let stem = stem.len().checked_sub(4).filter(|&n| stem[n..].eq_ignore_ascii_case(".csv")).map(|n| &stem[..n])?;
    SENSOR_FILES.iter().find_map(|&(name, sensor)| {
        let cut = stem.len().checked_sub(name.len())?;
        let (prefix, last) = (stem.get(..cut)?, stem.get(cut..)?);
        let separated = prefix.chars().next_back().is_none_or(|c| !c.is_ascii_alphanumeric());
        (last.eq_ignore_ascii_case(name) && separated).then_some((prefix, sensor))
    })
}

/// The samples of `other` at the times of `t_s` (nearest sample; both times ascending).
fn nearest(t_s: &[f64], other_t: &[f64], other: &[f32]) -> Vec<f32> {
    let mut j = 0;
    let mut out = Vec::with_capacity(3 * t_s.len());
    for &t in t_s {
        while j + 1 < other_t.len() && (other_t[j + 1] - t).abs() <= (other_t[j] - t).abs() {
            j += 1;
        }
        out.extend_from_slice(&other[3 * j..3 * j + 3]);
    }
    out
}

/// One module from the files of one export: total acceleration (m/s², with g), gyroscope
/// (rad/s) and optionally magnetometer (µT), on the accelerometer's time axis.
pub fn combine(
    acc: (Vec<f64>, Vec<f32>),
    gyr: (Vec<f64>, Vec<f32>),
    mag: Option<(Vec<f64>, Vec<f32>)>,
) -> Result<ImportedModule, String> {
    if acc.0.is_empty() || gyr.0.is_empty() {
        return Err(format!("{NAME}: the accelerometer or the gyroscope file has no samples"));
    }
    let mut out = ImportedModule::new(NAME);
    out.gyr_rad_s = nearest(&acc.0, &gyr.0, &gyr.1);
    if let Some((mt, m)) = mag.filter(|m| !m.0.is_empty()) {
        out.mag = nearest(&acc.0, &mt, &m);
        out.mag_unit = Some(MagUnit::Microtesla);
    }
    out.t_s = acc.0;
    out.acc_m_s2 = acc.1;
    Ok(out)
}

/// What a file alone (or an export without its gyroscope or accelerometer) is told.
fn missing_files(prefix: &str, have: &[Sensor]) -> String {
    let has = |s| have.contains(&s);
    let mut need = Vec::new();
    let acceleration = has(Sensor::TotalAcceleration) || (has(Sensor::Accelerometer) && has(Sensor::Gravity));
    if !acceleration {
        need.push(if has(Sensor::Accelerometer) {
            format!("{prefix}Gravity.csv (or {prefix}TotalAcceleration.csv)")
        } else {
            format!("{prefix}TotalAcceleration.csv")
        });
    }
    if !has(Sensor::Gyroscope) {
        need.push(format!("{prefix}Gyroscope.csv"));
    }
    let mag = if has(Sensor::Magnetometer) { "" } else { " (and Magnetometer.csv for the heading)" };
    format!(
        "{NAME}: Sensor Logger writes each sensor to its own file; open {} of the same export together with \
         this{mag}",
        need.join(" and ")
    )
}

/// The modules of the files of one or more exports, one per export (files grouped by the name
/// before the sensor's). Files of sensors the fusion does not use are left out; a sensor file
/// whose name does not say its sensor, two files of one sensor, or an export without its
/// accelerometer or gyroscope is an error naming the files.
pub fn join(files: Vec<ExportFile>) -> Result<Vec<ImportedModule>, String> {
    type Group = (String, Vec<(Sensor, ExportFile)>);
    let mut groups: Vec<Group> = Vec::new();
    for f in files.into_iter().filter(|f| !f.t_s.is_empty()) {
        let Some((prefix, sensor)) = sensor_of_file(&f.file_name) else {
            if f.file_name.is_empty() {
                return Err(format!(
                    "{NAME}: this file holds one sensor (Sensor Logger writes each to its own file); open \
                     TotalAcceleration.csv and Gyroscope.csv (and Magnetometer.csv for the heading) of the same \
                     export together"
                ));
            }
            return Err(format!(
                "{NAME}: '{}' holds x, y, z samples, but its name does not say which sensor (Sensor Logger names \
                 its files TotalAcceleration.csv, Gyroscope.csv, Magnetometer.csv, …)",
                f.file_name
            ));
        };
        let prefix = prefix.to_string();
        let i = groups.iter().position(|g| g.0 == prefix).unwrap_or_else(|| {
            groups.push((prefix, Vec::new()));
            groups.len() - 1
        });
        if let Some((_, same)) = groups[i].1.iter().find(|(s, _)| *s == sensor) {
            return Err(format!(
                "{NAME}: '{}' and '{}' hold the same sensor; open the files of one export at a time",
                same.file_name, f.file_name
            ));
        }
        groups[i].1.push((sensor, f));
    }
    if groups.is_empty() {
        return Err(format!(
            "{NAME}: none of the files holds accelerometer or gyroscope samples (Sensor Logger writes them to \
             TotalAcceleration.csv and Gyroscope.csv)"
        ));
    }
    groups.into_iter().map(|(prefix, files)| join_export(&prefix, files)).collect()
}

fn join_export(prefix: &str, mut files: Vec<(Sensor, ExportFile)>) -> Result<ImportedModule, String> {
    let have: Vec<Sensor> = files.iter().map(|f| f.0).collect();
    let mut take = |s: Sensor| files.iter().position(|f| f.0 == s).map(|i| files.swap_remove(i).1);
    let (total, acc, gravity) = (take(Sensor::TotalAcceleration), take(Sensor::Accelerometer), take(Sensor::Gravity));
    let (gyr, mag) = (take(Sensor::Gyroscope), take(Sensor::Magnetometer));
    let acc = match (total, acc, gravity) {
        (Some(t), _, _) => Some((t.t_s, t.xyz)),
        // Without TotalAcceleration.csv: the user acceleration plus gravity (nearest samples).
        (None, Some(a), Some(g)) => {
            let g_at_a = nearest(&a.t_s, &g.t_s, &g.xyz);
            Some((a.t_s, a.xyz.iter().zip(g_at_a).map(|(a, g)| a + g).collect()))
        }
        _ => None,
    };
    let (Some(acc), Some(gyr)) = (acc, gyr) else {
        return Err(missing_files(prefix, &have));
    };
    let mut m = combine(acc, (gyr.t_s, gyr.xyz), mag.map(|f| (f.t_s, f.xyz)))?;
    m.name = prefix.trim_end_matches(|c: char| !c.is_ascii_alphanumeric()).to_string();
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sensor_and_the_export_come_from_the_file_name() {
        assert_eq!(sensor_of_file("Gyroscope.csv"), Some(("", Sensor::Gyroscope)));
        assert_eq!(sensor_of_file("walk 2/totalacceleration.CSV"), Some(("walk 2/", Sensor::TotalAcceleration)));
        assert_eq!(sensor_of_file("sensor-logger-Magnetometer.csv.gz"), Some(("sensor-logger-", Sensor::Magnetometer)));
        assert_eq!(sensor_of_file("GyroscopeUncalibrated.csv"), None);
        assert_eq!(sensor_of_file("MyGyroscope.csv"), None);
        assert_eq!(sensor_of_file("Location.csv"), None);
    }

    #[test]
    fn a_file_alone_is_told_which_files_it_needs() {
        let e = missing_files("", &[Sensor::Gyroscope]);
        assert!(e.contains("open TotalAcceleration.csv of the same export"), "{e}");
        let e = missing_files("walk/", &[Sensor::Accelerometer, Sensor::Magnetometer]);
        assert!(e.contains("walk/Gravity.csv (or walk/TotalAcceleration.csv) and walk/Gyroscope.csv"), "{e}");
        assert!(!e.contains("for the heading"), "{e}");
    }
}
