//! Readers of recorded data: the module's log files (and the app's recordings, same format) and
//! CSV files in the BROAD column layout.

pub mod broad_csv;
pub mod import;
pub mod module_file;
pub mod physical_units;
pub mod recording;
pub mod sd_log;
