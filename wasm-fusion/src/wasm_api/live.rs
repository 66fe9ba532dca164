//! A live stream from one serial link (one module, or several modules by node id) for the
//! browser's worker: bytes in; samples out in physical units with the default filter's
//! orientation next to the module's own; every other message (device info, status,
//! calibration, ACK/NACK) as a plain object. Units and fusion are the same code as for logs.

use js_sys::Array;
use wasm_bindgen::prelude::*;

use super::fusion::euler_deg_from_quaternions;
use super::protocol::message_object;
use crate::filters::registry::{build_online, FILTER_NAMES};
use crate::filters::{MargSample, OrientationFilter};
use crate::log::physical_units::{onboard_nwu_to_enu, SensorModels, STANDARD_GRAVITY_M_S2};
use crate::log::sd_log::RESTART_GAP_US;
use crate::orientation::{change_earth_frame, EarthFrame, EulerZyx};
use crate::protocol::encoder::encode_version;
use crate::protocol::frame::PROTOCOL_VERSION;
use crate::protocol::messages::{Calibration, Command, DeviceInfo, Sample};
use crate::protocol::{Decoded, Decoder, Message};
use crate::sync::clock_fit::{ClockFitSettings, ClockFitter};

/// Floats per sample row of [`LiveSession::take_samples`].
pub const LIVE_ROW: usize = 36;

struct LiveNode {
    node_id: u8,
    filter: Box<dyn OrientationFilter>,
    /// Device time of the node's first sample, µs: the node's time axis starts there.
    t0_us: u64,
    /// Time axis value at `t0_us`, s: after the module restarted (its clock went back), the
    /// axis goes on after a marked gap (`RESTART_GAP_US`) instead of jumping back.
    t0_s: f64,
    /// Time axis value of the node's last sample, s.
    last_t_s: f64,
    last_t_us: u64,
}

#[wasm_bindgen]
pub struct LiveSession {
    decoder: Decoder,
    decoded: Vec<Decoded>,
    filter_name: String,
    info: Option<DeviceInfo>,
    calibration: Option<Calibration>,
    models: Option<SensorModels>,
    nodes: Vec<LiveNode>,
    rows: Vec<f32>,
    /// Sequence number of the last frame this session encoded.
    seq: u8,
    /// Protocol version of the device's frames (its answers, its bad-version NACK): requests are
    /// framed in it. Before anything was heard, this crate's version.
    device_version: u8,
    /// The module's clock on the host's, from its TIME_SYNC answers (one module per link: the
    /// first node's); started again when the module restarts.
    clock: ClockFitter,
}

#[wasm_bindgen]
impl LiveSession {
    /// `filter`: a filter name of the crate, or "" for the default.
    #[wasm_bindgen(constructor)]
    pub fn new(filter: &str) -> Result<LiveSession, JsError> {
        let filter_name = if filter.is_empty() { FILTER_NAMES[0] } else { filter }.to_string();
        build_online(&filter_name, "").map_err(|e| JsError::new(&e))?;
        Ok(Self {
            decoder: Decoder::new(),
            decoded: Vec::new(),
            filter_name,
            info: None,
            calibration: None,
            models: None,
            nodes: Vec::new(),
            rows: Vec::new(),
            seq: 0,
            device_version: PROTOCOL_VERSION,
            clock: ClockFitter::new(ClockFitSettings::default()),
        })
    }

    /// Floats per row of `takeSamples`: node id, t (s since the node's first sample),
    /// acc x y z (m/s²), gyr x y z (rad/s), mag x y z (µT or local field), filter quaternion
    /// w x y z (ENU), on-board quaternion w x y z (ENU), filter flags, SAMPLE flags, then
    /// yaw pitch roll (°) of the filter and of the on-board quaternion, then the SAMPLE's raw
    /// counts acc x y z, gyr x y z, mag x y z (what calibration fits take).
    #[wasm_bindgen(getter, js_name = rowLength)]
    pub fn row_length(&self) -> usize {
        LIVE_ROW
    }

    /// Feed bytes from the link. Returns the messages other than samples, as objects.
    pub fn push(&mut self, bytes: &[u8]) -> Array {
        self.decoded.clear();
        self.decoder.push(bytes, &mut self.decoded);
        let others = Array::new();
        for i in 0..self.decoded.len() {
            let d = self.decoded[i];
            // A version-1 module answers a version-2 request with NACK bad_version in a version-1
            // frame: from then on the requests are framed in version 1 (their layouts are the
            // same), and its answers, which name no request, are matched by type.
            self.device_version = d.version;
            match &d.message {
                Message::Sample(s) => self.sample(s),
                other => {
                    match other {
                        Message::DeviceInfo(info) => {
                            self.info = Some(*info);
                            self.update_models();
                        }
                        Message::Calibration { block, .. } => {
                            self.calibration = Some(*block);
                            self.update_models();
                        }
                        Message::TimeSync(t) => self.clock.push(t.host_t_us, t.t_us),
                        _ => {}
                    }
                    others.push(&message_object(&d));
                }
            }
        }
        others
    }

    /// Sample rows since the last call (see `rowLength`).
    #[wasm_bindgen(js_name = takeSamples)]
    pub fn take_samples(&mut self) -> Vec<f32> {
        std::mem::take(&mut self.rows)
    }

    /// Decoder counters: frames, and dropped frames by reason (an object).
    pub fn stats(&self) -> js_sys::Object {
        let mut o = super::protocol::JsObject(js_sys::Object::new());
        crate::protocol::describe::describe_stats(&self.decoder.stats, &mut o);
        o.0
    }

    /// Frames dropped on the link (bad COBS, CRC, length, …).
    #[wasm_bindgen(getter, js_name = linkErrors)]
    pub fn link_errors(&self) -> u32 {
        self.decoder.stats.errors()
    }

    /// A stored calibration (not the identity) is known and applied.
    #[wasm_bindgen(getter)]
    pub fn calibrated(&self) -> bool {
        self.models.is_some_and(|m| m.calibrated)
    }

    /// Restart the orientation of every node (e.g. after a gap), keeping device info.
    pub fn reset(&mut self) {
        self.nodes.clear();
        self.clock.reset();
    }

    /// Frame a request without arguments for the link, numbering the frames of this session and
    /// in the device's protocol version: "cal_get", or a command of `encodeSimpleCommand`.
    pub fn command(&mut self, name: &str) -> Result<Vec<u8>, JsError> {
        let message = match name {
            "cal_get" => Message::CalGet,
            _ => Message::Command(super::protocol::simple_command(name)?),
        };
        Ok(self.frame(&message))
    }

    /// Frame a CAL_SET (see `encodeCalSet`) numbered by this session.
    #[wasm_bindgen(js_name = calSet)]
    pub fn cal_set(&mut self, cal_seq: u32, flags: u16, coefficients: &[f32]) -> Result<Vec<u8>, JsError> {
        let block = super::protocol::calibration_block(cal_seq, flags, coefficients)?;
        Ok(self.frame(&Message::CalSet(block)))
    }

    /// Frame a `start_log_session` (docs/protocol.md, "Sessions"): the module starts a log file
    /// with `session_id` in its LOG_START; *Record on modules* sends one id to every module.
    #[wasm_bindgen(js_name = startLogSession)]
    pub fn start_log_session(&mut self, session_id: u32) -> Vec<u8> {
        self.frame(&Message::Command(Command::StartLogSession { session_id }))
    }

    /// Frame a `time_beacon` carrying the host's clock, µs (the app: `(performance.timeOrigin +
    /// performance.now()) * 1000`); the TIME_SYNC answers feed `clock`.
    #[wasm_bindgen(js_name = timeBeacon)]
    pub fn time_beacon(&mut self, host_t_us: f64) -> Vec<u8> {
        self.frame(&Message::Command(Command::TimeBeacon { host_t_us: host_t_us.max(0.0) as u64 }))
    }

    /// The module's time axis (the rows' t) on the host's clock, fitted to its beacons (offset and
    /// drift, `crate::sync::clock_fit`): `[t_ref_s, host_ref_ms, drift_ppm, beacons]`, so that
    /// `host_ms = host_ref_ms + (t − t_ref_s) · 1000 · (1 − drift_ppm · 1e-6)`; empty before the
    /// first TIME_SYNC or the first sample.
    pub fn clock(&self) -> Vec<f64> {
        let (Some(fit), Some(node)) = (self.clock.fit(), self.nodes.first()) else { return Vec::new() };
        let t_ref_s = node.t0_s + (fit.map.device_ref_us as f64 - node.t0_us as f64) * 1e-6;
        vec![t_ref_s, fit.map.host_ref_us * 1e-3, fit.map.drift_ppm, fit.beacons as f64]
    }

    /// Sequence number of the last frame `command` or `calSet` made: the device's answer
    /// carries it as `req_seq`.
    #[wasm_bindgen(getter, js_name = lastSeq)]
    pub fn last_seq(&self) -> u8 {
        self.seq
    }

    /// Protocol version the requests are framed in: the version of the device's last frame (2
    /// before any).
    #[wasm_bindgen(getter, js_name = deviceVersion)]
    pub fn device_version(&self) -> u8 {
        self.device_version
    }
}

impl LiveSession {
    fn frame(&mut self, message: &Message) -> Vec<u8> {
        self.seq = self.seq.wrapping_add(1);
        encode_version(message, self.device_version, self.seq)
    }

    fn update_models(&mut self) {
        self.models = self.info.as_ref().map(|info| SensorModels::new(info, self.calibration.as_ref()));
    }

    fn sample(&mut self, s: &Sample) {
        // A sample before DEVICE_INFO: its scale factors are unknown.
        let Some(models) = self.models else { return };
        let i = match self.nodes.iter().position(|n| n.node_id == s.node_id) {
            Some(i) => i,
            None => {
                let filter = build_online(&self.filter_name, "").expect("checked in new()");
                self.nodes.push(LiveNode {
                    node_id: s.node_id,
                    filter,
                    t0_us: s.t_us,
                    t0_s: 0.0,
                    last_t_s: 0.0,
                    last_t_us: s.t_us,
                });
                self.nodes.len() - 1
            }
        };
        let restarted = s.t_us < self.nodes[i].last_t_us;
        if restarted {
            self.clock.reset(); // its clock began again: the pairs before are of another epoch
        }
        let node = &mut self.nodes[i];
        let v = |a: [i16; 3]| a.map(f64::from);
        let acc = models.acc.apply(v(s.acc)).map(|g| g * STANDARD_GRAVITY_M_S2);
        let gyr = models.gyr.apply(v(s.gyr));
        let mag = models.mag.apply(v(s.mag));
        if restarted {
            // The module restarted: its clock began again at 0. Continue the axis after the
            // same marked gap as a log file's reader leaves (its real length is unknown).
            node.t0_us = s.t_us;
            node.t0_s = node.last_t_s + RESTART_GAP_US as f64 * 1e-6;
        }
        let t_s = node.t0_s + (s.t_us - node.t0_us) as f64 * 1e-6;
        node.last_t_s = t_s;
        node.last_t_us = s.t_us;
        let flags = node.filter.update(&MargSample { t_s, acc_m_s2: acc, gyr_rad_s: gyr, mag_ut: mag });
        let q = change_earth_frame(&node.filter.orientation(), node.filter.earth_frame(), EarthFrame::Enu);
        self.rows.push(f32::from(s.node_id));
        self.rows.push(t_s as f32);
        self.rows.extend(acc.iter().chain(&gyr).chain(&mag).map(|&v| v as f32));
        let onboard = onboard_nwu_to_enu(s.quat_wxyz);
        self.rows.extend([q.w, q.i, q.j, q.k].map(|v| v as f32));
        self.rows.extend(onboard);
        self.rows.push(f32::from(flags));
        self.rows.push(f32::from(s.flags));
        self.rows.extend(EulerZyx::from_orientation(&q).to_degrees().map(|v| v as f32));
        self.rows.extend(euler_deg_from_quaternions(&onboard));
        self.rows.extend(s.acc.iter().chain(&s.gyr).chain(&s.mag).map(|&c| f32::from(c)));
    }
}
