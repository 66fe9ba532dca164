//! One way into recorded data: bytes of a log file or a CSV file → modules with samples in
//! physical units, plus what the file says about itself and what could not be read.

use super::broad_csv;
use super::import::sensor_logger_csv::{self, ExportFile};
use super::import::{self, ColumnMapping, ColumnProposal, Imported, ImportedModule};
use super::physical_units::{MagUnit, PhysicalSamples, SensorModels};
use super::sd_log::{self, LogReader, LogReport};
use crate::protocol::messages::DeviceInfo;
use crate::sync::session_alignment::{align_session, ModuleAlignment, ModuleClock};
use crate::sync::sync_event::MotionTrack;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RecordingFormat {
    /// The module's log format (SD card, or the app's recording of a live stream).
    Log,
    /// Text: CSV in the BROAD column layout, or another tool's file (`Recording::importer`).
    Csv,
}

/// One module's data.
#[derive(Clone, Debug, Default)]
pub struct ModuleRecording {
    /// Name of the file the module came from (several files of one session can be opened together).
    pub file_name: String,
    /// Node id for logs; `None` for CSV.
    pub node_id: Option<u8>,
    /// Time (since the first sample of the file), sensors, and the on-board orientation.
    pub samples: PhysicalSamples,
    /// The module's own clock, s since its first sample, where `samples.t_s` was moved off it (the
    /// file's earliest sample of another module, the session's time base); empty: `samples.t_s`.
    /// The filters run on it, so a track fused while the file is read (before the session's
    /// time base is known) is the track of the whole file.
    pub clock_t_s: Vec<f64>,
    /// Reference orientation (e.g. optical, sensor-to-ENU), 4 per sample, or empty.
    pub truth_enu_wxyz: Vec<f32>,
    /// Samples missing according to the device's frame counter.
    pub missing_samples: u32,
    /// Times the module's clock started again (each a marked gap, `sd_log::RESTART_GAP_US`).
    pub restarts: u32,
    /// The module's clock at `t_s` = 0 (µs since its boot; logs only).
    pub device_t0_us: u64,
    /// Time-sync pairs it logged or answered: host µs, module µs.
    pub time_sync: Vec<(u64, u64)>,
    /// The session its log was started in (`start_log_session`), if any.
    pub session_id: Option<u32>,
    /// How `t_s` was put on the session's time base ([`Recording::align_session`]); `None`: the
    /// module's own clock.
    pub alignment: Option<ModuleAlignment>,
}

impl ModuleRecording {
    pub fn len(&self) -> usize {
        self.samples.t_s.len()
    }

    pub fn is_empty(&self) -> bool {
        self.samples.t_s.is_empty()
    }

    /// The samples for a filter, on the module's own clock (`clock_t_s`).
    pub fn series(&self) -> crate::filters::SampleSeries<'_> {
        let s = &self.samples;
        let t_s = if self.clock_t_s.is_empty() { &s.t_s } else { &self.clock_t_s };
        crate::filters::SampleSeries { t_s, acc_m_s2: &s.acc_m_s2, gyr_rad_s: &s.gyr_rad_s, mag_ut: &s.mag }
    }

    /// Keep the module's own clock before `samples.t_s` is moved off it.
    fn keep_clock(&mut self) {
        if self.clock_t_s.is_empty() {
            self.clock_t_s = self.samples.t_s.clone();
        }
    }

    /// Mean sampling rate, Hz.
    pub fn rate_hz(&self) -> f64 {
        let (n, t) = (self.len(), &self.samples.t_s);
        if n < 2 {
            return f64::NAN;
        }
        (n - 1) as f64 / (t[n - 1] - t[0])
    }
}

/// A whole recorded file.
#[derive(Clone, Debug)]
pub struct Recording {
    pub format: RecordingFormat,
    pub modules: Vec<ModuleRecording>,
    pub device_info: Option<DeviceInfo>,
    /// A stored calibration (not the identity) was in force.
    pub calibrated: bool,
    /// Battery voltage over time: (s since the first sample, mV).
    pub battery: Vec<(f64, u16)>,
    /// For logs: what decoded and what was skipped.
    pub report: Option<LogReport>,
    /// The other tool's format the file was read as (`log::import`), `None` for logs and BROAD CSV.
    pub importer: Option<&'static str>,
    /// Files of a Sensor Logger export (one sensor each), waiting for the export's other files:
    /// [`Recording::complete_session`] joins them into modules once every file is in.
    pub sensor_logger_files: Vec<ExportFile>,
}

impl Recording {
    /// Name every module after the file it came from.
    pub fn set_file_name(&mut self, name: &str) {
        for m in &mut self.modules {
            // A sensor named in the file (an OpenSim IMU column) keeps its name after the file's.
            m.file_name = if m.file_name.is_empty() { name.to_string() } else { format!("{name}: {}", m.file_name) };
        }
        // A Sensor Logger file's name says which sensor it holds.
        for f in &mut self.sensor_logger_files {
            f.file_name = name.to_string();
        }
    }

    /// Add the modules of another file of the same session. Each file's time axis starts at its
    /// own first sample: the modules' clocks are separate, so the files are aligned at their
    /// starts (as when logging was started on all modules together). The file summary (device,
    /// calibration, battery) stays the first file's; the damage counts add up, the located
    /// stretches stay the first file's (their offsets are within one file).
    pub fn absorb(&mut self, other: Recording) {
        debug_assert!(self.modules.iter().all(|m| m.alignment.is_none()), "absorb before align_session");
        if self.modules.is_empty() && self.importer.is_none() {
            self.importer = other.importer; // a session that started with Sensor Logger files
        }
        self.modules.extend(other.modules);
        self.sensor_logger_files.extend(other.sensor_logger_files);
        self.calibrated &= other.calibrated;
        match (&mut self.report, other.report) {
            (Some(a), Some(b)) => {
                a.bytes_total += b.bytes_total;
                a.bytes_skipped += b.bytes_skipped;
                a.truncated_tail |= b.truncated_tail;
                a.stopped_at = a.stopped_at.or(b.stopped_at);
                a.ignored_frames += b.ignored_frames;
                let s = &mut a.stats;
                let t = b.stats;
                s.frames += t.frames;
                s.cobs_errors += t.cobs_errors;
                s.crc_errors += t.crc_errors;
                s.oversize += t.oversize;
                s.too_short += t.too_short;
                s.bad_version += t.bad_version;
                s.unknown_type += t.unknown_type;
                s.unknown_command += t.unknown_command;
                s.bad_length += t.bad_length;
            }
            (a @ None, b) => *a = b,
            _ => {}
        }
    }
}

impl Recording {
    /// Once every file of a session is in: join the files of Sensor Logger exports into modules
    /// (an export missing its accelerometer or gyroscope file is an error naming the files it
    /// needs), then put every module on the session's time base ([`Self::align_session`]).
    pub fn complete_session(&mut self) -> Result<(), String> {
        self.join_sensor_logger_files()?;
        self.align_session();
        Ok(())
    }

    /// Join the files of Sensor Logger exports read so far into modules, one per export
    /// (`sensor_logger_csv::join`). Does nothing when there are none.
    pub fn join_sensor_logger_files(&mut self) -> Result<(), String> {
        if self.sensor_logger_files.is_empty() {
            return Ok(());
        }
        let joined = sensor_logger_csv::join(std::mem::take(&mut self.sensor_logger_files))?;
        joined.iter().try_for_each(ImportedModule::check)?;
        let mut rec = recording_from_import(joined)?;
        rec.set_file_name("Sensor Logger");
        self.modules.extend(rec.modules);
        Ok(())
    }

    /// Put every module's `t_s` on the session's time base (time-sync beacons, else sync events,
    /// else the starts: `crate::sync::session_alignment`), once all files of the session are in.
    /// Does nothing the second time.
    pub fn align_session(&mut self) {
        if self.format != RecordingFormat::Log || self.modules.iter().any(|m| m.alignment.is_some()) {
            return;
        }
        let clocks: Vec<ModuleClock> = self
            .modules
            .iter()
            .map(|m| ModuleClock {
                motion: MotionTrack {
                    t_s: &m.samples.t_s,
                    acc_m_s2: &m.samples.acc_m_s2,
                    gyr_rad_s: &m.samples.gyr_rad_s,
                },
                device_t0_us: m.device_t0_us,
                beacons: &m.time_sync,
            })
            .collect();
        let alignments = align_session(&clocks);
        for (m, a) in self.modules.iter_mut().zip(alignments) {
            if a.offset_s != 0.0 || a.scale != 1.0 {
                m.keep_clock();
            }
            m.samples.t_s.iter_mut().for_each(|t| *t = a.session_t_s(*t));
            m.alignment = Some(a);
        }
    }
}

/// Open a file from its (decompressed) bytes: a file that holds a whole recording (a file of a
/// Sensor Logger export alone is refused, naming the files it needs: [`open_files`]).
pub fn open(bytes: &[u8]) -> Result<Recording, String> {
    open_files(&[("", bytes)])
}

/// Open the files of one session together (`(file name, decompressed bytes)`, modules named after
/// their files; "" leaves them unnamed): one module per module log or CSV, one per Sensor Logger
/// export. The modules keep their own clocks (`Recording::align_session` puts them on one).
/// Errors name the file.
pub fn open_files(files: &[(&str, &[u8])]) -> Result<Recording, String> {
    let named = |name: &str, e: String| if name.is_empty() { e } else { format!("{name}: {e}") };
    let mut rec: Option<Recording> = None;
    for &(name, bytes) in files {
        let mut reader = RecordingReader::new();
        reader.push(bytes);
        let mut one = reader.finish().map_err(|e| named(name, e))?;
        if !name.is_empty() {
            one.set_file_name(name);
        }
        match rec.as_mut() {
            Some(r) => r.absorb(one),
            None => rec = Some(one),
        }
    }
    let mut rec = rec.ok_or("no files given")?;
    if files.len() == 1 {
        rec.join_sensor_logger_files().map_err(|e| named(files[0].0, e))?;
    } else {
        rec.join_sensor_logger_files()?;
    }
    Ok(rec)
}

/// How many leading bytes decide whether a file is a log or text.
const SNIFF_LEN: usize = 512;

/// Opens a file fed in chunks: logs are decoded as the bytes arrive (a large file is never held
/// whole); CSV text is collected and parsed at the end.
#[derive(Debug)]
pub enum RecordingReader {
    Sniffing(Vec<u8>),
    Log(Box<StreamedLog>),
    Text(Vec<u8>),
    /// Not a file the app can open (binary but not a log, or CSV text too large): the reason.
    /// Further bytes are ignored, so the caller can stop reading.
    Rejected(String),
}

/// CSV text is held whole and parsed at the end; BROAD trials are a few MB, an hour at 100 Hz
/// ≈ 50 MB. Larger text is refused rather than exhausting WASM memory.
pub const MAX_CSV_BYTES: usize = 512 << 20;

const NOT_A_RECORDING: &str = "the file is neither a module log nor a CSV text file";

impl Default for RecordingReader {
    fn default() -> Self {
        Self::new()
    }
}

impl RecordingReader {
    pub fn new() -> Self {
        Self::Sniffing(Vec::with_capacity(SNIFF_LEN))
    }

    pub fn push(&mut self, chunk: &[u8]) {
        match self {
            Self::Sniffing(head) => {
                head.extend_from_slice(chunk);
                if head.len() >= SNIFF_LEN {
                    self.decide();
                }
            }
            Self::Log(r) => r.push(chunk),
            Self::Text(t) if t.len() + chunk.len() > MAX_CSV_BYTES => {
                *self = Self::Rejected(format!(
                    "the CSV text is larger than {} MB, more than the app can open",
                    MAX_CSV_BYTES >> 20
                ));
            }
            Self::Text(t) => t.extend_from_slice(chunk),
            Self::Rejected(_) => {}
        }
    }

    /// Nothing more can come of further bytes (a rejected file, or a log whose sample budget is
    /// spent): the caller may stop reading.
    pub fn is_done(&self) -> bool {
        match self {
            Self::Rejected(_) => true,
            Self::Log(r) => r.reader.is_full(),
            _ => false,
        }
    }

    /// For a CSV no importer knows (once all bytes are pushed): the guessed column mapping, or
    /// why none can read it. `None` for logs and files an importer reads.
    pub fn column_proposal(&self) -> Option<ColumnProposal> {
        match self {
            Self::Sniffing(t) | Self::Text(t)
                if !sd_log::looks_like_log(t) && !looks_binary(&t[..t.len().min(SNIFF_LEN)]) =>
            {
                import::column_proposal(std::str::from_utf8(t).ok()?)
            }
            _ => None,
        }
    }

    fn decide(&mut self) {
        if let Self::Sniffing(head) = self {
            let head = std::mem::take(head);
            *self = if sd_log::looks_like_log(&head) {
                let mut r = StreamedLog { reader: LogReader::new(), models: None, converted: Vec::new() };
                r.push(&head);
                Self::Log(Box::new(r))
            } else if looks_binary(&head[..head.len().min(SNIFF_LEN)]) {
                Self::Rejected(NOT_A_RECORDING.into()) // decided from the head: a 2 GB image is not read through
            } else {
                Self::Text(head)
            };
        }
    }

    pub fn finish(self) -> Result<Recording, String> {
        self.finish_with_mapping(None)
    }

    /// A log's modules decoded so far, in physical units on their own clocks (`clock_t_s`), in
    /// the order of the finished recording's modules: node id and samples. Empty for text, and
    /// until the log's DEVICE_INFO and first sample are in.
    pub fn modules_so_far(&self) -> Vec<(u8, &PhysicalSamples)> {
        match self {
            Self::Log(r) => r.converted.iter().map(|(id, s)| (*id, s)).collect(),
            _ => Vec::new(),
        }
    }

    /// Like [`Self::finish`]; a CSV no importer knows is read with `mapping`.
    pub fn finish_with_mapping(mut self, mapping: Option<&ColumnMapping>) -> Result<Recording, String> {
        self.decide();
        match self {
            Self::Log(r) => r.finish(),
            Self::Text(t) => open_text(&t, mapping),
            Self::Rejected(reason) => Err(reason),
            Self::Sniffing(_) => unreachable!("decide() leaves the sniffing state"),
        }
    }
}

/// A log read in chunks: each chunk's samples are converted to physical units as they come (what
/// the finished recording holds, `modules_so_far` shows them while the file is read).
#[derive(Debug)]
pub struct StreamedLog {
    reader: LogReader,
    /// The sensor models the samples were converted with, and whether they were made with the
    /// header's CALIBRATION (then final: the log's first DEVICE_INFO and CALIBRATION are the ones
    /// in force for the whole file).
    models: Option<(SensorModels, bool)>,
    /// Per node of the log with samples (in the order they first sent one): id, samples so far.
    converted: Vec<(u8, PhysicalSamples)>,
}

impl StreamedLog {
    fn push(&mut self, chunk: &[u8]) {
        self.reader.push(chunk);
        let log = self.reader.log_so_far_mut();
        let Some(info) = log.device_info else { return };
        if log.sample_count() == 0 {
            return; // the calibration frame follows DEVICE_INFO: convert from the first sample on
        }
        let (models, final_models) = self
            .models
            .get_or_insert_with(|| (SensorModels::new(&info, log.calibration.as_ref()), log.calibration.is_some()));
        // With the header's CALIBRATION in (the first one counts), the models are final: the
        // counts converted are let go. Without it they are kept, to be converted again at the end
        // with a CALIBRATION that comes later.
        let final_models = *final_models;
        for node in log.nodes.iter_mut().filter(|n| !n.is_empty()) {
            let i = match self.converted.iter().position(|(id, _)| *id == node.node_id) {
                Some(i) => i,
                None => {
                    let empty = PhysicalSamples { mag_unit: Some(models.mag_unit), ..Default::default() };
                    self.converted.push((node.node_id, empty));
                    self.converted.len() - 1
                }
            };
            models.apply_from(node, &mut self.converted[i].1);
            if final_models {
                node.drop_counts();
            }
        }
    }

    /// The recording: the samples converted while reading, when the header frames they were
    /// converted with are the log's (else converted again). The first DEVICE_INFO and CALIBRATION
    /// count, so only a CALIBRATION that came after the samples were converted without one
    /// changes the models. (Asked by presence, not by comparing the frames: a block holding NaN
    /// is not equal to itself, and its counts were let go.)
    fn finish(self) -> Result<Recording, String> {
        let log = self.reader.finish();
        let kept = match self.models {
            Some((_, with_calibration)) if with_calibration || log.calibration.is_none() => self.converted,
            _ => Vec::new(),
        };
        recording_from_log(log, kept)
    }
}

/// Not text: a NUL byte, or bytes that are not UTF-8 (a sequence cut at the end of the head is
/// not counted). Called on exactly the first `SNIFF_LEN` bytes, so the decision does not depend
/// on how the file was chunked.
fn looks_binary(head: &[u8]) -> bool {
    head.contains(&0) || std::str::from_utf8(head).is_err_and(|e| e.error_len().is_some())
}

/// Open a text file: the BROAD layout (a `t_s` column), else another tool's format.
pub fn open_text(bytes: &[u8], mapping: Option<&ColumnMapping>) -> Result<Recording, String> {
    if bytes.is_empty() {
        return Err("the file is empty".into());
    }
    let text = std::str::from_utf8(bytes).map_err(|_| NOT_A_RECORDING.to_string())?;
    let broad = text.lines().find(|l| !l.trim().is_empty()).is_some_and(|h| h.split(',').any(|c| c.trim() == "t_s"));
    if !broad {
        return match import::import_text(text, mapping)? {
            Imported::Modules(modules) => recording_from_import(modules),
            Imported::SensorLoggerFile(file) => Ok(Recording {
                format: RecordingFormat::Csv,
                modules: Vec::new(),
                device_info: None,
                calibrated: false,
                battery: Vec::new(),
                report: None,
                importer: Some(sensor_logger_csv::NAME),
                sensor_logger_files: vec![file],
            }),
        };
    }
    let csv = broad_csv::parse(text)?;
    let t0 = csv.t_s[0];
    Ok(Recording {
        format: RecordingFormat::Csv,
        modules: vec![ModuleRecording {
            file_name: String::new(),
            node_id: None,
            samples: PhysicalSamples {
                t_s: csv.t_s.iter().map(|t| t - t0).collect(),
                mag_unit: (!csv.mag_ut.is_empty()).then_some(MagUnit::Microtesla),
                acc_m_s2: csv.acc_m_s2,
                gyr_rad_s: csv.gyr_rad_s,
                mag: csv.mag_ut,
                onboard_enu_wxyz: Vec::new(),
            },
            truth_enu_wxyz: csv.truth_wxyz.iter().map(|&v| v as f32).collect(),
            missing_samples: 0,
            restarts: 0,
            ..Default::default()
        }],
        device_info: None,
        calibrated: false,
        battery: Vec::new(),
        report: None,
        importer: None,
        sensor_logger_files: Vec::new(),
    })
}

fn recording_from_import(modules: Vec<ImportedModule>) -> Result<Recording, String> {
    let importer = modules.first().map(|m| m.format);
    let modules = modules
        .into_iter()
        .map(|m| {
            let t0 = m.t_s[0];
            let n = m.t_s.len();
            // An orientation table has no sensor samples: NaN (skipped by the filters' sample guard).
            let or_nan = |v: Vec<f32>| if v.is_empty() { vec![f32::NAN; 3 * n] } else { v };
            ModuleRecording {
                file_name: m.name,
                node_id: None,
                samples: PhysicalSamples {
                    t_s: m.t_s.iter().map(|t| t - t0).collect(),
                    acc_m_s2: or_nan(m.acc_m_s2),
                    gyr_rad_s: or_nan(m.gyr_rad_s),
                    mag_unit: m.mag_unit.filter(|_| !m.mag.is_empty()),
                    mag: m.mag,
                    onboard_enu_wxyz: m.orientation_wxyz,
                },
                ..Default::default()
            }
        })
        .collect();
    Ok(Recording {
        format: RecordingFormat::Csv,
        modules,
        device_info: None,
        calibrated: false,
        battery: Vec::new(),
        report: None,
        importer,
        sensor_logger_files: Vec::new(),
    })
}

/// The recording of a log; `converted`: nodes' samples already in physical units (`StreamedLog`),
/// by node id (the others are converted here).
fn recording_from_log(log: sd_log::LogFile, mut converted: Vec<(u8, PhysicalSamples)>) -> Result<Recording, String> {
    if log.sample_count() == 0 {
        return Err(format!(
            "no samples could be read ({} of {} bytes did not decode)",
            log.report.bytes_skipped, log.report.bytes_total
        ));
    }
    let info = log.device_info.ok_or("the log has no DEVICE_INFO frame: the sensor scale factors are unknown")?;
    let models = SensorModels::new(&info, log.calibration.as_ref());
    let t0_us = log.nodes.iter().filter_map(|n| n.t_us.first().copied()).min().unwrap_or(0);
    let modules = log
        .nodes
        .iter()
        .filter(|node| !node.is_empty())
        .map(|node| {
            let samples = match converted.iter().position(|(id, _)| *id == node.node_id) {
                // Converted while read; anything the reader's end added is converted here.
                Some(i) => {
                    let mut s = std::mem::take(&mut converted[i].1);
                    models.apply_from(node, &mut s);
                    s
                }
                None => models.apply(node),
            };
            let mut m = ModuleRecording {
                file_name: String::new(),
                node_id: Some(node.node_id),
                samples,
                clock_t_s: Vec::new(),
                truth_enu_wxyz: Vec::new(),
                missing_samples: node.seq_gaps,
                restarts: node.restarts,
                device_t0_us: t0_us,
                time_sync: node.time_sync.clone(),
                session_id: log.log_start.map(|l| l.session_id).filter(|&id| id != 0),
                alignment: None,
            };
            // Modules of one file share the device clock origin of the earliest sample.
            let offset_s = node.t_us.first().map_or(0.0, |&t| (t - t0_us) as f64 * 1e-6);
            if offset_s != 0.0 {
                m.keep_clock();
            }
            m.samples.t_s.iter_mut().for_each(|t| *t += offset_s);
            m
        })
        .collect();
    Ok(Recording {
        format: RecordingFormat::Log,
        modules,
        device_info: Some(info),
        calibrated: models.calibrated,
        battery: log.status.iter().map(|s| (s.t_us.saturating_sub(t0_us) as f64 * 1e-6, s.battery_mv)).collect(),
        report: Some(log.report),
        importer: None,
        sensor_logger_files: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::encode;
    use crate::protocol::messages::{Calibration, Message, Reply};
    use crate::testkit::protocol_examples;

    #[test]
    fn a_log_read_in_chunks_keeps_what_it_converted_when_its_calibration_holds_nan() {
        // Found by the log_frames fuzz target: a CALIBRATION holding NaN is not equal to itself,
        // so the end of the read took the models as changed and converted again from counts it
        // had let go (a panic). The header's first frames count, whatever they hold.
        let mut bytes = vec![0u8];
        let mut block = Calibration::identity();
        block.acc_sigma_g = [f32::NAN; 3];
        bytes.extend(encode(&Message::DeviceInfo(protocol_examples::device_info()), 0));
        bytes.extend(encode(&Message::Calibration { reply: Reply::NONE, block }, 1));
        for i in 0..200u64 {
            let mut s = protocol_examples::sample();
            s.t_us = 1_000_000 + 10_000 * i;
            bytes.extend(encode(&Message::Sample(s), (i + 2) as u8));
        }
        let mut reader = RecordingReader::new();
        for c in bytes.chunks(97) {
            reader.push(c);
        }
        let (chunked, whole) = (reader.finish().unwrap(), open(&bytes).unwrap());
        assert_eq!(chunked.modules.len(), 1);
        let (a, b) = (&chunked.modules[0].samples, &whole.modules[0].samples);
        assert_eq!(a.t_s, b.t_s);
        assert_eq!(a.acc_m_s2, b.acc_m_s2);
        assert_eq!(a.t_s.len(), 200);
    }

    #[test]
    fn binary_that_is_not_a_log_is_refused_from_its_head() {
        let mut r = RecordingReader::new();
        r.push(&[0u8; 4096]); // a sparse or zeroed file
        assert!(r.is_done(), "no need to read the rest of it");
        r.push(&[0u8; 4096]);
        assert_eq!(r.finish().unwrap_err(), NOT_A_RECORDING);
        let mut r = RecordingReader::new();
        r.push(&[0xffu8; 600]);
        assert!(r.is_done());
        // Text whose head ends inside a UTF-8 sequence is still text.
        let mut text = "t_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n".repeat(12).into_bytes();
        text.truncate(511);
        text.extend_from_slice("µ".as_bytes());
        let mut r = RecordingReader::new();
        r.push(&text);
        assert!(!r.is_done());
    }

    #[test]
    fn text_or_binary_is_decided_on_the_same_head_however_the_file_is_chunked() {
        // Found by the recording_reader fuzz target: NUL bytes after the first 512 bytes made a
        // whole-file read refuse the file as binary, while a read in 256-byte chunks parsed it as
        // CSV and reported a bad number.
        let mut file = "t_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n0,0,0,9.8,0,0,0\n".repeat(12).into_bytes();
        file.truncate(600);
        file.extend_from_slice(&[0u8; 40]);
        file.extend_from_slice(b"1,0,0,9.8,0,0,0\n");
        let whole = open(&file).map(|_| ()).unwrap_err();
        let mut r = RecordingReader::new();
        for c in file.chunks(256) {
            r.push(c);
        }
        assert_eq!(r.finish().map(|_| ()).unwrap_err(), whole);
    }

    #[test]
    fn opens_csv_and_reports_foreign_files() {
        let csv = b"t_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n5,0,0,9.8,0,0,0\n5.01,0,0,9.8,0,0,0\n";
        let r = open(csv).unwrap();
        assert_eq!(r.format, RecordingFormat::Csv);
        assert_eq!(r.modules[0].samples.t_s, vec![0.0, 5.01 - 5.0]);
        assert!(open(&[]).unwrap_err().contains("empty"));
        assert!(open(&[0xff, 0xfe, 0x00, 0x01]).unwrap_err().contains("neither"));
        let garbage_log = [0u8, 0x55, 0x66, 0x00, 0x12, 0x00];
        assert!(open(&garbage_log).is_err());
    }
}
