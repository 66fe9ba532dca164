//! Recordings written by other tools, read from their text: each format in its own file, tried
//! in turn by [`import_text`] (the one entry, behind `log::recording`): OpenSim orientation
//! tables, x-IMU3 CSV, Xsens MT Manager exports, phyphox CSV, Sensor Logger CSV (one sensor per
//! file: its files are joined once all are in, [`sensor_logger_csv::join`]); any other CSV
//! needs a [`ColumnMapping`] ([`generic_csv::propose`] guesses one). Units and axes come from
//! the headers; a file that cannot be read gets an error naming the reason.

pub mod generic_csv;
pub mod opensim_sto;
pub mod phyphox_csv;
pub mod sensor_logger_csv;
pub mod text_table;
pub mod x_imu3_csv;
pub mod xsens_mt_export;

pub use generic_csv::{ColumnMapping, ColumnProposal};
use text_table::TextTable;

use crate::log::physical_units::MagUnit;

/// The start of the error for a CSV whose columns no importer knows and no mapping was given.
pub const NEEDS_MAPPING: &str = "the columns are not a layout the app knows";

/// One sensor's samples from another tool, in the crate's units (time in s as the file has it;
/// m/s², rad/s; magnetometer in `mag_unit`).
#[derive(Clone, Debug, Default)]
pub struct ImportedModule {
    /// The format's name (`x_imu3_csv::NAME`, …).
    pub format: &'static str,
    /// The sensor's name in the file (e.g. an OpenSim IMU column), or empty.
    pub name: String,
    pub t_s: Vec<f64>,
    pub acc_m_s2: Vec<f32>,
    pub gyr_rad_s: Vec<f32>,
    pub mag: Vec<f32>,
    pub mag_unit: Option<MagUnit>,
    /// The tool's own orientation, `[w, x, y, z]` per sample, or empty.
    pub orientation_wxyz: Vec<f32>,
}

impl ImportedModule {
    pub fn new(format: &'static str) -> Self {
        Self { format, ..Default::default() }
    }

    /// Samples, times finite and not going backwards.
    pub(crate) fn check(&self) -> Result<(), String> {
        let f = self.format;
        if self.t_s.is_empty() {
            return Err(format!("{f}: the file has a header but no samples"));
        }
        if let Some(i) = self.t_s.iter().position(|t| !t.is_finite()) {
            return Err(format!("{f}: sample {} has no time", i + 1));
        }
        if let Some(i) = self.t_s.windows(2).position(|w| w[1] < w[0]) {
            return Err(format!("{f}: the time goes backwards at sample {}", i + 2));
        }
        Ok(())
    }
}

/// What a text file of another tool holds.
#[derive(Debug)]
pub enum Imported {
    Modules(Vec<ImportedModule>),
    /// One file of a Sensor Logger export: joined with the export's other files once all are in.
    SensorLoggerFile(sensor_logger_csv::ExportFile),
}

/// The modules of a text file of another tool. `mapping` is used only for a CSV no importer
/// knows; without one such a file is refused with [`NEEDS_MAPPING`].
pub fn import_text(text: &str, mapping: Option<&ColumnMapping>) -> Result<Imported, String> {
    let modules = if opensim_sto::detect(text) {
        opensim_sto::read(text)?
    } else {
        let t = TextTable::parse(text)?;
        vec![if x_imu3_csv::detect(&t) {
            x_imu3_csv::read(&t)?
        } else if xsens_mt_export::detect(&t) {
            xsens_mt_export::read(&t)?
        } else if phyphox_csv::detect(&t) {
            phyphox_csv::read(&t)?
        } else if sensor_logger_csv::is_export_table(&t) {
            return sensor_logger_csv::read_export_file(&t).map(Imported::SensorLoggerFile);
        } else if let Some(m) = mapping {
            generic_csv::read(&t, m)?
        } else {
            return Err(needs_mapping(&t));
        }]
    };
    modules.iter().try_for_each(ImportedModule::check)?;
    Ok(Imported::Modules(modules))
}

fn needs_mapping(t: &TextTable) -> String {
    match generic_csv::propose(t).problem {
        Some(why) => format!("{NEEDS_MAPPING}, and it cannot be mapped: {why}"),
        None => format!("{NEEDS_MAPPING}: choose which column is time and which are the sensor axes"),
    }
}

/// For a CSV that needs a mapping: the guess (or why none can read it). `None` for files an
/// importer reads without one.
pub fn column_proposal(text: &str) -> Option<ColumnProposal> {
    if opensim_sto::detect(text) {
        return None;
    }
    let t = TextTable::parse(text).ok()?;
    let known = x_imu3_csv::detect(&t)
        || xsens_mt_export::detect(&t)
        || phyphox_csv::detect(&t)
        || sensor_logger_csv::is_export_table(&t)
        || t.column("t_s").is_some(); // the BROAD layout
    (!known).then(|| generic_csv::propose(&t))
}
