//! What every message says, field by field: the one mapping from messages to named fields,
//! given to a [`FieldSink`]: as [`Json`] values here ([`message_json`], [`messages_json`],
//! [`stats_json`]: the shared test vectors, native tools; f32 fields through [`Json::from_f32`],
//! so they print as the shortest decimal that reads back as the same f32) and as JavaScript
//! objects by `wasm_api::protocol` (no text formatting in the .wasm). Field names are those of
//! docs/protocol.md ("The JSON form"): `type`, `version` and `seq` on every message, the
//! [`Reply`] fields on every answer, enum values by name (a value without a name as its number).

use super::decoder::{DecodeStats, Decoded};
use super::messages::*;
use crate::json::Json;

/// Receives the fields of one object.
pub trait FieldSink {
    fn num(&mut self, key: &str, v: f64);
    fn f32(&mut self, key: &str, v: f32);
    fn bool(&mut self, key: &str, v: bool);
    fn str(&mut self, key: &str, v: &str);
    fn nums(&mut self, key: &str, v: &[f64]);
    fn f32s(&mut self, key: &str, v: &[f32]);
}

fn ints<S: FieldSink, T: Copy + Into<f64>>(o: &mut S, key: &str, v: &[T]) {
    let v: Vec<f64> = v.iter().map(|&x| x.into()).collect();
    o.nums(key, &v);
}

fn hex(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    bytes.iter().flat_map(|b| [DIGITS[(b >> 4) as usize] as char, DIGITS[(b & 15) as usize] as char]).collect()
}

/// The `type` name of a message.
pub fn type_name(m: &Message) -> &'static str {
    match m {
        Message::Sample(_) => "sample",
        Message::Status(_) => "status",
        Message::DeviceInfo(_) => "device_info",
        Message::LogStart(_) => "log_start",
        Message::Command(_) => "command",
        Message::Ack(_) => "ack",
        Message::Nack(_) => "nack",
        Message::CalGet => "cal_get",
        Message::CalSet(_) => "cal_set",
        Message::Calibration { .. } => "calibration",
        Message::CalAck(_) => "cal_ack",
        Message::TimeSync(_) => "time_sync",
        Message::SelfTestResult(_) => "self_test_result",
    }
}

fn calibration<S: FieldSink>(o: &mut S, c: &Calibration) {
    o.num("format", f64::from(c.format));
    o.num("cal_seq", f64::from(c.seq));
    o.num("flags", f64::from(c.flags));
    o.f32s("acc_x", &c.acc_x);
    o.f32s("acc_sigma_g", &c.acc_sigma_g);
    o.f32s("gyr_offset", &c.gyr_offset);
    o.f32s("gyr_sigma", &c.gyr_sigma);
    o.f32s("mag_mr", &c.mag_mr);
    o.f32s("mag_mr0", &c.mag_mr0);
    if c.format == CAL_FORMAT_GYR_MATRIX {
        o.f32s("gyr_m", &c.gyr_m);
    }
    o.num("crc", f64::from(c.crc));
    o.bool("crc_ok", c.crc_ok());
}

fn command_name(c: &Command) -> &'static str {
    match c {
        Command::StartStream => "start_stream",
        Command::StopStream => "stop_stream",
        Command::SetRate { .. } => "set_rate",
        Command::StartLog => "start_log",
        Command::StopLog => "stop_log",
        Command::SetNodeId { .. } => "set_node_id",
        Command::SaveCalibration => "save_calibration",
        Command::Reboot => "reboot",
        Command::GetInfo => "get_info",
        Command::GetStatus => "get_status",
        Command::SimSetMotion { .. } => "sim_set_motion",
        Command::SimSetPose { .. } => "sim_set_pose",
        Command::SimSetErrorModel(_) => "sim_set_error_model",
        Command::TimeBeacon { .. } => "time_beacon",
        Command::StartLogSession { .. } => "start_log_session",
        Command::SimSetClockPpm { .. } => "sim_set_clock_ppm",
        Command::SimSetGyrMatrix { .. } => "sim_set_gyr_matrix",
        Command::SelfTest => "self_test",
    }
}

/// An enum field: its name when it has one, else its number.
fn named<S: FieldSink>(o: &mut S, key: &str, names: &[&str], v: u8) {
    match names.get(usize::from(v)) {
        Some(name) if v > 0 || names[0] != "none" => o.str(key, name),
        _ => o.num(key, f64::from(v)),
    }
}

fn reply<S: FieldSink>(o: &mut S, r: &Reply) {
    o.num("req_seq", f64::from(r.req_seq));
    o.num("req_type", f64::from(r.req_type));
    o.num("opcode", f64::from(r.opcode));
}

/// Describe one decoded message, field by field, to `o` (which has just begun an object).
pub fn describe_message<S: FieldSink>(d: &Decoded, o: &mut S) {
    o.str("type", type_name(&d.message));
    o.num("version", f64::from(d.version));
    o.num("seq", f64::from(d.seq));
    let r = d.message.reply();
    if crate::protocol::messages::has_reply(2, d.message.msg_type()) {
        reply(o, &r);
    }
    match &d.message {
        Message::Sample(s) => {
            o.num("t_us", s.t_us as f64);
            o.num("node_id", f64::from(s.node_id));
            o.num("flags", f64::from(s.flags));
            ints(o, "acc", &s.acc);
            ints(o, "gyr", &s.gyr);
            ints(o, "mag", &s.mag);
            o.num("temp_cdeg", f64::from(s.temp_cdeg));
            o.f32s("quat_wxyz", &s.quat_wxyz);
        }
        Message::Status(s) => {
            o.num("t_us", s.t_us as f64);
            o.num("battery_mv", f64::from(s.battery_mv));
            o.bool("charging", s.charging);
            o.bool("power_good", s.power_good);
            named(o, "sd_state", &sd_state::NAMES, s.sd_state);
            o.num("samples_dropped", f64::from(s.samples_dropped));
            o.num("rx_errors", f64::from(s.rx_errors));
            o.num("rate_hz", f64::from(s.rate_hz));
            o.num("node_id", f64::from(s.node_id));
            o.num("flags", f64::from(s.flags));
            o.num("log_file", f64::from(s.log_file));
        }
        Message::DeviceInfo(i) => {
            ints(o, "fw_version", &i.fw_version);
            o.num("protocol_version", f64::from(i.protocol_version));
            o.str("serial", &hex(&i.serial));
            o.num("node_id", f64::from(i.node_id));
            o.num("hw_flags", f64::from(i.hw_flags));
            o.num("acc_range_g", f64::from(i.acc_range_g));
            o.num("mag_range_gauss", f64::from(i.mag_range_gauss));
            o.num("gyr_range_dps", f64::from(i.gyr_range_dps));
            o.f32("acc_mg_per_lsb", i.acc_mg_per_lsb);
            o.f32("gyr_mdps_per_lsb", i.gyr_mdps_per_lsb);
            o.f32("mag_mgauss_per_lsb", i.mag_mgauss_per_lsb);
            o.num("max_rate_hz", f64::from(i.max_rate_hz));
            o.num("protocol_revision", f64::from(i.protocol_revision));
        }
        Message::LogStart(l) => {
            o.num("log_format", f64::from(l.log_format));
            o.num("file_no", f64::from(l.file_no));
            o.num("t_us", l.t_us as f64);
            o.num("rate_hz", f64::from(l.rate_hz));
            o.num("session_id", f64::from(l.session_id));
        }
        Message::Command(c) => {
            o.str("command", command_name(c));
            match c {
                Command::SetRate { rate_hz } => o.num("rate_hz", f64::from(*rate_hz)),
                Command::SetNodeId { node_id } => o.num("node_id", f64::from(*node_id)),
                Command::SimSetMotion { profile, rate_dps } => {
                    o.num("profile", f64::from(*profile));
                    o.f32("rate_dps", *rate_dps);
                }
                Command::SimSetPose { quat_wxyz } => o.f32s("quat_wxyz", quat_wxyz),
                Command::SimSetErrorModel(e) => {
                    o.f32s("acc_matrix", &e.acc_matrix);
                    o.f32s("acc_offset", &e.acc_offset);
                    o.f32s("gyr_offset", &e.gyr_offset);
                    o.f32s("mag_matrix", &e.mag_matrix);
                    o.f32s("mag_offset", &e.mag_offset);
                }
                Command::TimeBeacon { host_t_us } => o.num("host_t_us", *host_t_us as f64),
                Command::StartLogSession { session_id } => o.num("session_id", f64::from(*session_id)),
                Command::SimSetClockPpm { ppm } => o.f32("ppm", *ppm),
                Command::SimSetGyrMatrix { gyr_matrix } => o.f32s("gyr_matrix", gyr_matrix),
                _ => {}
            }
        }
        Message::Ack(_) => {}
        Message::Nack(n) => named(o, "reason", &nack_reason::NAMES, n.reason),
        Message::CalGet => {}
        Message::CalSet(c) | Message::Calibration { block: c, .. } => calibration(o, c),
        Message::CalAck(a) => {
            o.num("cal_seq", f64::from(a.seq));
            o.num("crc", f64::from(a.crc));
        }
        Message::TimeSync(t) => {
            o.num("host_t_us", t.host_t_us as f64);
            o.num("t_us", t.t_us as f64);
        }
        // Each item as `<name>_result` (0 not checked, 1 pass, 2 fail) and `<name>` (the value).
        Message::SelfTestResult(t) => {
            for (name, item) in self_test::ITEMS.iter().zip(&t.items) {
                o.num(&format!("{name}_result"), f64::from(item.result));
                o.num(name, f64::from(item.value));
            }
        }
    }
}

/// Describe the decoder counters.
pub fn describe_stats<S: FieldSink>(s: &DecodeStats, o: &mut S) {
    for (k, v) in [
        ("frames", s.frames),
        ("cobs_errors", s.cobs_errors),
        ("crc_errors", s.crc_errors),
        ("oversize", s.oversize),
        ("too_short", s.too_short),
        ("bad_version", s.bad_version),
        ("unknown_type", s.unknown_type),
        ("unknown_command", s.unknown_command),
        ("bad_length", s.bad_length),
    ] {
        o.num(k, f64::from(v));
    }
}

/// The fields as the members of a JSON object.
#[derive(Default)]
struct JsonFields(Vec<(String, Json)>);

impl JsonFields {
    fn push(&mut self, key: &str, v: Json) {
        self.0.push((key.to_string(), v));
    }
}

impl FieldSink for JsonFields {
    fn num(&mut self, key: &str, v: f64) {
        self.push(key, Json::Num(v));
    }
    fn f32(&mut self, key: &str, v: f32) {
        self.push(key, Json::from_f32(v));
    }
    fn bool(&mut self, key: &str, v: bool) {
        self.push(key, Json::Bool(v));
    }
    fn str(&mut self, key: &str, v: &str) {
        self.push(key, Json::Str(v.to_string()));
    }
    fn nums(&mut self, key: &str, v: &[f64]) {
        self.push(key, Json::nums(v));
    }
    fn f32s(&mut self, key: &str, v: &[f32]) {
        self.push(key, Json::Arr(v.iter().map(|&x| Json::from_f32(x)).collect()));
    }
}

/// One decoded message as a JSON object.
pub fn message_json(d: &Decoded) -> Json {
    let mut o = JsonFields::default();
    describe_message(d, &mut o);
    Json::Obj(o.0)
}

/// A list of decoded messages as a JSON array.
pub fn messages_json(list: &[Decoded]) -> Json {
    Json::Arr(list.iter().map(message_json).collect())
}

/// Decoder counters as a JSON object.
pub fn stats_json(s: &DecodeStats) -> Json {
    let mut o = JsonFields::default();
    describe_stats(s, &mut o);
    Json::Obj(o.0)
}
