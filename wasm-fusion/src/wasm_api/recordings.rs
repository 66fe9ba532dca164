//! Recorded files (module logs, the app's recordings, BROAD-layout CSV) for the browser: read
//! in chunks, then per module the samples, orientation tracks from any source (computed once and
//! kept here, in WASM memory), differences between sources, and min/max envelopes for plots.

use std::collections::HashMap;

use wasm_bindgen::prelude::*;

use super::fusion::{angle_between_deg, euler_deg_from_quaternions, FusionResult};
use crate::envelope::{envelope, flag_envelope};
use crate::filters::chunked_track::ChunkedTrack;
use crate::filters::registry::{run_batch, FILTER_NAMES};
use crate::filters::SampleSeries;
use crate::json::Json;
use crate::log::import::{opensim_sto, ColumnMapping};
use crate::log::physical_units::{MagUnit, PhysicalSamples};
use crate::log::recording::{self, ModuleRecording, Recording, RecordingFormat, RecordingReader};
use crate::log::sd_log;
use crate::orientation::EarthFrame;

/// The module's own orientation estimate, as a source name.
pub const ONBOARD: &str = "on-board";
/// A reference orientation in the file (e.g. optical motion capture), as a source name.
pub const REFERENCE: &str = "reference";

/// An orientation track of one module (sensor-to-ENU).
struct Track {
    quat_wxyz: Vec<f32>,
    euler_deg: Vec<f32>,
    /// Empty for the on-board and reference tracks.
    flags: Vec<u16>,
}

/// Reads a file fed in chunks (`push`), then `finish` opens it. With `fuseWhileReading`, a log's
/// modules are fused as their samples come, so what was read can be shown (`loaded…`, `plot`)
/// while the rest of the file is read.
#[wasm_bindgen]
pub struct RecordingReaderJs {
    inner: Option<RecordingReader>,
    bytes: usize,
    /// The online filter run while reading, and per module decoded so far its track.
    fusing: Option<(String, Vec<StreamedTrack>)>,
}

/// A module's track fused while its file is read: the filter's state carried from chunk to chunk.
struct StreamedTrack {
    fusion: ChunkedTrack,
    track: Track,
}

#[wasm_bindgen]
impl RecordingReaderJs {
    #[wasm_bindgen(constructor)]
    pub fn new() -> RecordingReaderJs {
        Self { inner: Some(RecordingReader::new()), bytes: 0, fusing: None }
    }

    /// Fuse a log's modules with the online `filter` (default settings, sensor-to-ENU) as their
    /// samples are read; the finished recording keeps these tracks (the same as fused after
    /// reading: the filters run on each module's own clock, `ModuleRecording::clock_t_s`).
    #[wasm_bindgen(js_name = fuseWhileReading)]
    pub fn fuse_while_reading(&mut self, filter: &str) -> Result<(), JsError> {
        ChunkedTrack::new(filter, "", EarthFrame::Enu).map_err(|e| JsError::new(&e))?;
        self.fusing = Some((filter.to_string(), Vec::new()));
        Ok(())
    }

    pub fn push(&mut self, chunk: &[u8]) -> Result<(), JsError> {
        let reader = self.inner.as_mut().ok_or_else(|| JsError::new("the reader is finished"))?;
        reader.push(chunk);
        self.bytes += chunk.len();
        if let Some((filter, tracks)) = &mut self.fusing {
            for (k, (_, samples)) in reader.modules_so_far().into_iter().enumerate() {
                if k == tracks.len() {
                    let fusion = ChunkedTrack::new(filter, "", EarthFrame::Enu).map_err(|e| JsError::new(&e))?;
                    tracks.push(StreamedTrack {
                        fusion,
                        track: Track { quat_wxyz: Vec::new(), euler_deg: Vec::new(), flags: Vec::new() },
                    });
                }
                let t = &mut tracks[k];
                let from = t.track.flags.len();
                let (x, y) = (3 * from, 4 * from);
                let s = samples;
                let mag = if s.mag.is_empty() { &s.mag[..] } else { &s.mag[x..] };
                let new = SampleSeries {
                    t_s: &s.t_s[from..],
                    acc_m_s2: &s.acc_m_s2[x..],
                    gyr_rad_s: &s.gyr_rad_s[x..],
                    mag_ut: mag,
                };
                t.fusion.push(&new, &mut t.track.quat_wxyz, &mut t.track.flags);
                t.track.euler_deg.extend(euler_deg_from_quaternions(&t.track.quat_wxyz[y..]));
            }
        }
        Ok(())
    }

    /// Modules decoded (and fused) so far (`fuseWhileReading`), in the finished recording's order.
    #[wasm_bindgen(getter, js_name = loadedModules)]
    pub fn loaded_modules(&self) -> usize {
        self.fusing.as_ref().map_or(0, |(_, t)| t.len())
    }

    fn loaded(&self, k: usize) -> Result<(u8, &PhysicalSamples, &Track), JsError> {
        let tracks = self.fusing.as_ref().map(|(_, t)| t);
        let modules = self.inner.as_ref().map(RecordingReader::modules_so_far).unwrap_or_default();
        match (modules.get(k), tracks.and_then(|t| t.get(k))) {
            (Some(&(id, s)), Some(t)) => Ok((id, s, &t.track)),
            _ => Err(JsError::new(&format!("no module {k} read yet"))),
        }
    }

    /// Node id of loaded module k.
    #[wasm_bindgen(js_name = loadedNodeId)]
    pub fn loaded_node_id(&self, k: usize) -> Result<u8, JsError> {
        Ok(self.loaded(k)?.0)
    }

    /// "uT" or "local_field" (see `RecordingJs.magUnit`).
    #[wasm_bindgen(js_name = loadedMagUnit)]
    pub fn loaded_mag_unit(&self, k: usize) -> Result<String, JsError> {
        Ok(mag_unit_name(self.loaded(k)?.1.mag_unit).into())
    }

    /// Samples of module k read and fused so far.
    #[wasm_bindgen(js_name = loadedLength)]
    pub fn loaded_length(&self, k: usize) -> Result<usize, JsError> {
        Ok(self.loaded(k)?.2.flags.len())
    }

    /// Module k's time from sample `from` on, s on its own clock (since its first sample; the
    /// finished recording puts it on the session's time base).
    #[wasm_bindgen(js_name = loadedTS)]
    pub fn loaded_t_s(&self, k: usize, from: usize) -> Result<Vec<f64>, JsError> {
        let (_, s, t) = self.loaded(k)?;
        Ok(s.t_s[from..t.flags.len()].to_vec())
    }

    /// Module k's fused orientation from sample `from` on, `[w, x, y, z]` per sample.
    #[wasm_bindgen(js_name = loadedQuaternions)]
    pub fn loaded_quaternions(&self, k: usize, from: usize) -> Result<Vec<f32>, JsError> {
        Ok(self.loaded(k)?.2.quat_wxyz[4 * from..].to_vec())
    }

    #[wasm_bindgen(js_name = loadedEulerDeg)]
    pub fn loaded_euler_deg(&self, k: usize, from: usize) -> Result<Vec<f32>, JsError> {
        Ok(self.loaded(k)?.2.euler_deg[3 * from..].to_vec())
    }

    #[wasm_bindgen(js_name = loadedFlags)]
    pub fn loaded_flags(&self, k: usize, from: usize) -> Result<Vec<u16>, JsError> {
        Ok(self.loaded(k)?.2.flags[from..].to_vec())
    }

    /// `RecordingJs.plot` of what module k has loaded: "acc", "gyr", "mag", "euler:<the filter
    /// fused while reading>" (other sources and comparisons need the whole file).
    pub fn plot(&self, k: usize, channel: &str, from_s: f64, to_s: f64, buckets: usize) -> Result<Vec<f32>, JsError> {
        let (_, s, track) = self.loaded(k)?;
        let n = track.flags.len();
        let t = &s.t_s[..n];
        let filter = self.fusing.as_ref().map_or("", |(f, _)| f.as_str());
        let values = match channel.split_once(':') {
            Some(("euler", source)) if source == filter => &track.euler_deg[..],
            Some(_) => return Err(JsError::new(&format!("'{channel}' is shown once the whole file is read"))),
            None => sensor_channel(s, channel)?,
        };
        let values = if values.is_empty() { values } else { &values[..3 * n] }; // mag may be absent
        Ok(envelope(t, values, 3, 3, from_s, to_s, buckets))
    }

    /// `RecordingJs.plotFlags` of what module k has loaded (the filter fused while reading).
    #[wasm_bindgen(js_name = plotFlags)]
    pub fn plot_flags(&self, k: usize, from_s: f64, to_s: f64, buckets: usize) -> Result<Vec<u16>, JsError> {
        let (_, s, track) = self.loaded(k)?;
        Ok(flag_envelope(&s.t_s[..track.flags.len()], &track.flags, from_s, to_s, buckets))
    }

    #[wasm_bindgen(getter, js_name = bytesRead)]
    pub fn bytes_read(&self) -> usize {
        self.bytes
    }

    /// Further bytes change nothing (the file was refused, or the sample budget is spent): stop reading.
    #[wasm_bindgen(getter)]
    pub fn done(&self) -> bool {
        self.inner.as_ref().is_some_and(|r| r.is_done())
    }

    /// Open what was pushed. Errors say what is wrong with the file.
    pub fn finish(&mut self) -> Result<RecordingJs, JsError> {
        self.finish_with_mapping("")
    }

    /// For a CSV no importer knows, once everything is pushed: JSON `{headerLine, header,
    /// mapping, problem}`, the guessed column mapping (`ColumnMapping` text, or null) and why
    /// the file cannot be mapped (or null); `undefined` for every other file.
    #[wasm_bindgen(js_name = columnProposal)]
    pub fn column_proposal(&self) -> Option<String> {
        let p = self.inner.as_ref()?.column_proposal()?;
        let opt = |s: Option<String>| s.map_or(Json::Null, Json::Str);
        Some(
            Json::Obj(vec![
                ("headerLine".into(), Json::Str(p.header_line)),
                ("header".into(), Json::Arr(p.header.into_iter().map(Json::Str).collect())),
                ("mapping".into(), opt(p.mapping.map(|m| m.to_text()))),
                ("problem".into(), opt(p.problem)),
            ])
            .compact(),
        )
    }

    /// Like `finish`; a CSV no importer knows is read with `mapping` (the `ColumnMapping` text,
    /// e.g. "time=0 s; acc=1,2,3 g; gyr=4,5,6 deg/s"; "" for none).
    #[wasm_bindgen(js_name = finishWithMapping)]
    pub fn finish_with_mapping(&mut self, mapping: &str) -> Result<RecordingJs, JsError> {
        let mapping = match mapping.trim() {
            "" => None,
            m => Some(ColumnMapping::parse(m).map_err(|e| JsError::new(&format!("column mapping: {e}")))?),
        };
        let reader = self.inner.take().ok_or_else(|| JsError::new("the reader is finished"))?;
        let mut rec =
            reader.finish_with_mapping(mapping.as_ref()).map(RecordingJs::new).map_err(|e| JsError::new(&e))?;
        // The tracks fused while reading: module k of the log is module k of the recording when
        // it holds the samples they were fused from (else they are fused again on first use).
        if let Some((filter, tracks)) = self.fusing.take() {
            for (k, t) in tracks.into_iter().enumerate() {
                if rec.inner.modules.get(k).is_some_and(|m| m.len() == t.track.flags.len()) {
                    rec.tracks.insert((k, filter.clone()), t.track);
                }
            }
        }
        Ok(rec)
    }
}

impl Default for RecordingReaderJs {
    fn default() -> Self {
        Self::new()
    }
}

/// An opened recording.
#[wasm_bindgen]
pub struct RecordingJs {
    inner: Recording,
    tracks: HashMap<(usize, String), Track>,
}

/// Open a file from its bytes (decompress .gz first). Errors say what is wrong with the file.
#[wasm_bindgen(js_name = openRecording)]
pub fn open_recording(bytes: &[u8]) -> Result<RecordingJs, JsError> {
    recording::open(bytes).map(RecordingJs::new).map_err(|e| JsError::new(&e))
}

/// The session id in a log file's LOG_START, from its first bytes (`logSessionIdHeadLength` of
/// them): -1 when they hold none (a CSV, a live recording), 0 for a log of a plain `start_log`.
#[wasm_bindgen(js_name = logSessionId)]
pub fn log_session_id(head: &[u8]) -> f64 {
    sd_log::session_id_of(head).map_or(-1.0, f64::from)
}

/// How many bytes of a file's start `logSessionId` reads.
#[wasm_bindgen(js_name = logSessionIdHeadLength)]
pub fn log_session_id_head_length() -> usize {
    sd_log::SESSION_ID_HEAD_LEN
}

impl RecordingJs {
    fn new(inner: Recording) -> Self {
        Self { inner, tracks: HashMap::new() }
    }

    fn module(&self, i: usize) -> Result<&ModuleRecording, JsError> {
        self.inner
            .modules
            .get(i)
            .ok_or_else(|| JsError::new(&format!("no module {i} (the file has {})", self.inner.modules.len())))
    }

    /// The track of module `i` from `source`, computed on first use.
    fn track(&mut self, i: usize, source: &str) -> Result<&Track, JsError> {
        let key = (i, source.to_string());
        if !self.tracks.contains_key(&key) {
            let m = self.module(i)?;
            let given = |q: &[f32]| {
                if q.is_empty() {
                    Err(JsError::new(&format!("this file has no {source} orientation")))
                } else {
                    Ok(Track { quat_wxyz: q.to_vec(), euler_deg: euler_deg_from_quaternions(q), flags: Vec::new() })
                }
            };
            let track = match source {
                ONBOARD => given(&m.samples.onboard_enu_wxyz)?,
                REFERENCE => given(&m.truth_enu_wxyz)?,
                // Online filters straight to f32 (no whole-recording f64 and bias arrays: memory).
                filter => match ChunkedTrack::new(filter, "", EarthFrame::Enu) {
                    Ok(mut online) => {
                        let (mut quat_wxyz, mut flags) = (Vec::new(), Vec::new());
                        online.push(&m.series(), &mut quat_wxyz, &mut flags);
                        Track { euler_deg: euler_deg_from_quaternions(&quat_wxyz), quat_wxyz, flags }
                    }
                    Err(_) => {
                        let out = run_batch(filter, "", &m.series(), EarthFrame::Enu).map_err(|e| JsError::new(&e))?;
                        let quat_wxyz: Vec<f32> = out.quat_wxyz.iter().map(|&v| v as f32).collect();
                        Track { euler_deg: euler_deg_from_quaternions(&quat_wxyz), quat_wxyz, flags: out.flags }
                    }
                },
            };
            self.tracks.insert(key.clone(), track);
        }
        Ok(&self.tracks[&key])
    }
}

#[wasm_bindgen]
impl RecordingJs {
    /// "log" or "csv".
    #[wasm_bindgen(getter)]
    pub fn format(&self) -> String {
        match self.inner.format {
            RecordingFormat::Log => "log",
            RecordingFormat::Csv => "csv",
        }
        .into()
    }

    /// The other tool's format the file was read as ("x-IMU3 CSV", …), or "" (logs, BROAD CSV).
    #[wasm_bindgen(getter)]
    pub fn importer(&self) -> String {
        self.inner.importer.unwrap_or("").into()
    }

    /// OpenSim's orientation table (`.sto`, what OpenSense's IMU placer and IMU inverse
    /// kinematics read) of every module's track from `source`, on module 0's time axis (the
    /// others' nearest samples), one column per module named after its file (`<name>_imu`).
    #[wasm_bindgen(js_name = openSimSto)]
    pub fn opensim_sto(&mut self, source: &str) -> Result<String, JsError> {
        let n = self.inner.modules.len();
        for i in 0..n {
            self.track(i, source)?;
        }
        let t0 = self.module(0)?.samples.t_s.clone();
        let mut names = Vec::with_capacity(n);
        let mut tracks: Vec<Vec<f32>> = Vec::with_capacity(n);
        for (i, m) in self.inner.modules.iter().enumerate() {
            let q = &self.tracks[&(i, source.to_string())].quat_wxyz;
            let mut j = 0;
            let mut out = Vec::with_capacity(4 * t0.len());
            for &t in &t0 {
                let ts = &m.samples.t_s;
                while j + 1 < ts.len() && (ts[j + 1] - t).abs() <= (ts[j] - t).abs() {
                    j += 1;
                }
                out.extend_from_slice(&q[4 * j..4 * j + 4]);
            }
            tracks.push(out);
            names.push(opensim_sto::imu_column_name(&m.file_name, i, &names));
        }
        let rate = self.module(0)?.rate_hz();
        let refs: Vec<&[f32]> = tracks.iter().map(Vec::as_slice).collect();
        opensim_sto::write(rate, &t0, &names, &refs).map_err(|e| JsError::new(&e))
    }

    #[wasm_bindgen(getter, js_name = moduleCount)]
    pub fn module_count(&self) -> usize {
        self.inner.modules.len()
    }

    /// Name the modules after their file (before `absorb`ing other files; a Sensor Logger file's
    /// name says which sensor it holds).
    #[wasm_bindgen(js_name = setFileName)]
    pub fn set_file_name(&mut self, name: &str) {
        self.inner.set_file_name(name);
    }

    /// Add the modules of another file of the same session (then `completeSession`), with the
    /// tracks already fused.
    pub fn absorb(&mut self, other: RecordingJs) {
        let first = self.inner.modules.len();
        self.tracks.extend(other.tracks.into_iter().map(|((i, source), t)| ((first + i, source), t)));
        self.inner.absorb(other.inner);
    }

    /// Once all files are in: join the files of a Sensor Logger export into one module (an error
    /// names the files still needed), then put every module on the session's time base
    /// (time-sync beacons, else sync events, else the starts; `crate::sync::session_alignment`).
    #[wasm_bindgen(js_name = completeSession)]
    pub fn complete_session(&mut self) -> Result<(), JsError> {
        // The tracks stay: the filters ran on each module's own clock, which the session's time
        // base does not change (`ModuleRecording::clock_t_s`); joined modules come after the others.
        self.inner.complete_session().map_err(|e| JsError::new(&e))
    }

    /// How module i was aligned: "beacons", "sync_events", "start_event", "start_only",
    /// "reference" (the others were aligned to it by sync events), or "" before `completeSession`.
    #[wasm_bindgen(js_name = alignmentMethod)]
    pub fn alignment_method(&self, i: usize) -> Result<String, JsError> {
        Ok(self.module(i)?.alignment.map_or("", |a| a.method.name()).to_string())
    }

    /// `[offset_s, drift_ppm, beacons]` of module i's alignment (its t_s = 0 on the session's
    /// time base; how fast its clock ran, positive: fast), or empty before `completeSession`.
    #[wasm_bindgen(js_name = alignment)]
    pub fn alignment(&self, i: usize) -> Result<Vec<f64>, JsError> {
        Ok(self.module(i)?.alignment.map_or(Vec::new(), |a| vec![a.offset_s, a.drift_ppm(), a.beacons as f64]))
    }

    /// The session id in module i's log header (`start_log_session`), or -1.
    #[wasm_bindgen(js_name = sessionId)]
    pub fn session_id(&self, i: usize) -> Result<f64, JsError> {
        Ok(self.module(i)?.session_id.map_or(-1.0, f64::from))
    }

    /// The file module i came from.
    #[wasm_bindgen(js_name = fileName)]
    pub fn file_name(&self, i: usize) -> Result<String, JsError> {
        Ok(self.module(i)?.file_name.clone())
    }

    /// Node id of module i, or -1 (CSV).
    #[wasm_bindgen(js_name = nodeId)]
    pub fn node_id(&self, i: usize) -> Result<i32, JsError> {
        Ok(self.module(i)?.node_id.map_or(-1, i32::from))
    }

    /// Time since the first sample of the file, s; after `completeSession`, on the session's time
    /// base (0 at the session's earliest sample).
    #[wasm_bindgen(js_name = tS)]
    pub fn t_s(&self, i: usize) -> Result<Vec<f64>, JsError> {
        Ok(self.module(i)?.samples.t_s.clone())
    }

    #[wasm_bindgen(js_name = accMS2)]
    pub fn acc_m_s2(&self, i: usize) -> Result<Vec<f32>, JsError> {
        Ok(self.module(i)?.samples.acc_m_s2.clone())
    }

    #[wasm_bindgen(js_name = gyrRadS)]
    pub fn gyr_rad_s(&self, i: usize) -> Result<Vec<f32>, JsError> {
        Ok(self.module(i)?.samples.gyr_rad_s.clone())
    }

    /// Magnetometer (unit: `magUnit`), 3 per sample, or empty.
    pub fn mag(&self, i: usize) -> Result<Vec<f32>, JsError> {
        Ok(self.module(i)?.samples.mag.clone())
    }

    /// "uT", "local_field" (calibrated onto the unit sphere) or "" (no magnetometer).
    #[wasm_bindgen(js_name = magUnit)]
    pub fn mag_unit(&self, i: usize) -> Result<String, JsError> {
        Ok(mag_unit_name(self.module(i)?.samples.mag_unit).into())
    }

    /// Orientation sources of module i: the filters (default first), then "on-board" and
    /// "reference" when the file has them.
    pub fn sources(&self, i: usize) -> Result<Vec<String>, JsError> {
        let m = self.module(i)?;
        let mut out: Vec<String> = FILTER_NAMES.iter().map(|s| s.to_string()).collect();
        if !m.samples.onboard_enu_wxyz.is_empty() {
            out.push(ONBOARD.into());
        }
        if !m.truth_enu_wxyz.is_empty() {
            out.push(REFERENCE.into());
        }
        Ok(out)
    }

    /// Orientation of module i from `source`, `[w, x, y, z]` per sample (sensor-to-ENU).
    #[wasm_bindgen(js_name = trackQuaternions)]
    pub fn track_quaternions(&mut self, i: usize, source: &str) -> Result<Vec<f32>, JsError> {
        Ok(self.track(i, source)?.quat_wxyz.clone())
    }

    /// `[yaw, pitch, roll]` per sample, degrees, of that track.
    #[wasm_bindgen(js_name = trackEulerDeg)]
    pub fn track_euler_deg(&mut self, i: usize, source: &str) -> Result<Vec<f32>, JsError> {
        Ok(self.track(i, source)?.euler_deg.clone())
    }

    /// The filter's flags per sample (empty for on-board and reference).
    #[wasm_bindgen(js_name = trackFlags)]
    pub fn track_flags(&mut self, i: usize, source: &str) -> Result<Vec<u16>, JsError> {
        Ok(self.track(i, source)?.flags.clone())
    }

    /// Angle between the tracks of two sources, degrees per sample.
    #[wasm_bindgen(js_name = differenceDeg)]
    pub fn difference_deg(&mut self, i: usize, a: &str, b: &str) -> Result<Vec<f32>, JsError> {
        self.track(i, b)?;
        let qa = self.track(i, a)?.quat_wxyz.clone();
        Ok(angle_between_deg(&qa, &self.tracks[&(i, b.to_string())].quat_wxyz))
    }

    /// Min/max envelope of a channel of module i between `from_s` and `to_s` for a plot of
    /// `buckets` columns: `[t…, x…, y…, z…]` (see `envelope`). Channels: "acc" (m/s²), "gyr"
    /// (rad/s), "mag", "euler:<source>" (°), "difference:<a>:<b>" (°, one series).
    pub fn plot(
        &mut self,
        i: usize,
        channel: &str,
        from_s: f64,
        to_s: f64,
        buckets: usize,
    ) -> Result<Vec<f32>, JsError> {
        let mut parts = channel.splitn(3, ':');
        let parsed = (parts.next(), parts.next(), parts.next());
        // Compute what the channel needs first (mutable), then read without copying the arrays.
        let difference = match parsed {
            (Some("euler"), Some(source), None) => {
                self.track(i, source)?;
                None
            }
            (Some("difference"), Some(a), Some(b)) => Some(self.difference_deg(i, a, b)?),
            _ => None,
        };
        let m = self.module(i)?;
        let t = &m.samples.t_s;
        let env = |v: &[f32], ch| envelope(t, v, ch, ch, from_s, to_s, buckets);
        Ok(match parsed {
            (Some("euler"), Some(source), None) => env(&self.tracks[&(i, source.to_string())].euler_deg, 3),
            (Some("difference"), Some(_), Some(_)) => env(&difference.unwrap_or_default(), 1),
            (Some(sensor), None, _) => env(sensor_channel(&m.samples, sensor)?, 3),
            _ => return Err(JsError::new(&format!("unknown plot channel '{channel}'"))),
        })
    }

    /// The filter flags of a track, OR-ed per plot bucket (matching `plot`'s points).
    #[wasm_bindgen(js_name = plotFlags)]
    pub fn plot_flags(
        &mut self,
        i: usize,
        source: &str,
        from_s: f64,
        to_s: f64,
        buckets: usize,
    ) -> Result<Vec<u16>, JsError> {
        self.track(i, source)?;
        let t = &self.module(i)?.samples.t_s;
        let flags = &self.tracks[&(i, source.to_string())].flags;
        Ok(if flags.is_empty() { Vec::new() } else { flag_envelope(t, flags, from_s, to_s, buckets) })
    }

    #[wasm_bindgen(js_name = missingSamples)]
    pub fn missing_samples(&self, i: usize) -> Result<u32, JsError> {
        Ok(self.module(i)?.missing_samples)
    }

    /// Times the module's clock started again during the file (each a marked gap in its time axis).
    pub fn restarts(&self, i: usize) -> Result<u32, JsError> {
        Ok(self.module(i)?.restarts)
    }

    #[wasm_bindgen(js_name = rateHz)]
    pub fn rate_hz(&self, i: usize) -> Result<f64, JsError> {
        Ok(self.module(i)?.rate_hz())
    }

    /// Fuse module i with a filter of the crate (name, "key=value;…" settings), sensor-to-ENU.
    #[wasm_bindgen(js_name = fuseModule)]
    pub fn fuse_module(&self, i: usize, filter: &str, params: &str) -> Result<FusionResult, JsError> {
        let m = self.module(i)?;
        run_batch(filter, params, &m.series(), EarthFrame::Enu).map(Into::into).map_err(|e| JsError::new(&e))
    }

    /// "major.minor.patch" of the module's firmware, when the file says.
    #[wasm_bindgen(getter, js_name = firmwareVersion)]
    pub fn firmware_version(&self) -> Option<String> {
        self.inner.device_info.map(|i| format!("{}.{}.{}", i.fw_version[0], i.fw_version[1], i.fw_version[2]))
    }

    /// The module's serial number (96-bit id as hex), when the file says.
    #[wasm_bindgen(getter)]
    pub fn serial(&self) -> Option<String> {
        self.inner.device_info.map(|i| i.serial.iter().map(|b| format!("{b:02x}")).collect())
    }

    /// A stored calibration (not the identity) was in force.
    #[wasm_bindgen(getter)]
    pub fn calibrated(&self) -> bool {
        self.inner.calibrated
    }

    /// Battery samples: time s, then mV, alternating.
    #[wasm_bindgen(js_name = batteryTimeMv)]
    pub fn battery_time_mv(&self) -> Vec<f64> {
        self.inner.battery.iter().flat_map(|&(t, mv)| [t, f64::from(mv)]).collect()
    }

    #[wasm_bindgen(getter, js_name = bytesTotal)]
    pub fn bytes_total(&self) -> usize {
        self.inner.report.as_ref().map_or(0, |r| r.bytes_total)
    }

    #[wasm_bindgen(getter, js_name = bytesSkipped)]
    pub fn bytes_skipped(&self) -> usize {
        self.inner.report.as_ref().map_or(0, |r| r.bytes_skipped)
    }

    /// Damaged stretches: byte offset, then length, alternating.
    #[wasm_bindgen(js_name = skippedRanges)]
    pub fn skipped_ranges(&self) -> Vec<f64> {
        self.inner
            .report
            .as_ref()
            .map_or(Vec::new(), |r| r.skipped.iter().flat_map(|s| [s.offset as f64, s.len as f64]).collect())
    }

    /// Frames dropped by the decoder (bad COBS, CRC, length, …).
    #[wasm_bindgen(getter, js_name = framesDropped)]
    pub fn frames_dropped(&self) -> u32 {
        self.inner.report.as_ref().map_or(0, |r| r.stats.errors())
    }

    /// Reading stopped at this byte offset: the file holds more samples than the app keeps
    /// (`log::sd_log::MAX_LOG_SAMPLES`); -1 when the whole file was read.
    #[wasm_bindgen(getter, js_name = stoppedAt)]
    pub fn stopped_at(&self) -> f64 {
        self.inner.report.as_ref().and_then(|r| r.stopped_at).map_or(-1.0, |o| o as f64)
    }

    /// The file ends inside a frame.
    #[wasm_bindgen(getter, js_name = truncatedTail)]
    pub fn truncated_tail(&self) -> bool {
        self.inner.report.as_ref().is_some_and(|r| r.truncated_tail)
    }
}

fn mag_unit_name(unit: Option<MagUnit>) -> &'static str {
    match unit {
        Some(MagUnit::Microtesla) => "uT",
        Some(MagUnit::LocalField) => "local_field",
        None => "",
    }
}

/// A sensor's plot channel: "acc" (m/s²), "gyr" (rad/s), "mag", 3 values per sample.
fn sensor_channel<'a>(s: &'a PhysicalSamples, channel: &str) -> Result<&'a [f32], JsError> {
    match channel {
        "acc" => Ok(&s.acc_m_s2),
        "gyr" => Ok(&s.gyr_rad_s),
        "mag" => Ok(&s.mag),
        _ => Err(JsError::new(&format!("unknown plot channel '{channel}'"))),
    }
}
