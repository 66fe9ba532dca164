//! Link protocol API (docs/protocol.md). Decoding: feed the bytes of a serial port or a log
//! file in any chunks to a [`ProtocolDecoder`]; each call returns the messages completed by
//! that chunk as an array of plain objects, with the fields of the spec (the same as the JSON
//! of tests/vectors/protocol; `type` and `seq` on every message). Encoding: one function per
//! host→device message, returning the frame bytes.

use js_sys::{Array, Object, Reflect};
use wasm_bindgen::prelude::*;

use crate::protocol::describe::{describe_message, describe_stats, FieldSink};
use crate::protocol::frame::PROTOCOL_VERSION;
use crate::protocol::messages::{Calibration, Command, Message, CAL_FORMAT, CAL_FORMAT_GYR_MATRIX, IDENTITY_GYR_M};
use crate::protocol::{encode, Decoder};

/// Builds a JavaScript object from the described fields (numbers stay numbers: no text).
pub(crate) struct JsObject(pub(crate) Object);

impl JsObject {
    fn set(&self, key: &str, v: JsValue) {
        let _ = Reflect::set(&self.0, &JsValue::from_str(key), &v);
    }
}

impl FieldSink for JsObject {
    fn num(&mut self, key: &str, v: f64) {
        self.set(key, JsValue::from_f64(v));
    }
    fn f32(&mut self, key: &str, v: f32) {
        self.set(key, if v.is_finite() { JsValue::from_f64(v as f64) } else { JsValue::NULL });
    }
    fn bool(&mut self, key: &str, v: bool) {
        self.set(key, JsValue::from_bool(v));
    }
    fn str(&mut self, key: &str, v: &str) {
        self.set(key, JsValue::from_str(v));
    }
    fn nums(&mut self, key: &str, v: &[f64]) {
        self.set(key, v.iter().map(|&x| JsValue::from_f64(x)).collect::<Array>().into());
    }
    fn f32s(&mut self, key: &str, v: &[f32]) {
        let a: Array =
            v.iter().map(|&x| if x.is_finite() { JsValue::from_f64(x as f64) } else { JsValue::NULL }).collect();
        self.set(key, a.into());
    }
}

/// Streaming decoder for live streams and SD log files.
#[wasm_bindgen]
pub struct ProtocolDecoder {
    inner: Decoder,
    out: Vec<crate::protocol::Decoded>,
}

#[wasm_bindgen]
impl ProtocolDecoder {
    #[wasm_bindgen(constructor)]
    pub fn new() -> ProtocolDecoder {
        ProtocolDecoder { inner: Decoder::new(), out: Vec::new() }
    }

    /// Feed bytes; returns the messages they completed (an array of objects).
    pub fn push(&mut self, bytes: &[u8]) -> Array {
        self.out.clear();
        self.inner.push(bytes, &mut self.out);
        self.out.iter().map(message_object).collect()
    }

    /// Counters: frames delivered, and dropped frames by reason.
    pub fn stats(&self) -> Object {
        let mut o = JsObject(Object::new());
        describe_stats(&self.inner.stats, &mut o);
        o.0
    }
}

/// A decoded message as a plain JavaScript object (the fields of the spec).
pub(crate) fn message_object(d: &crate::protocol::Decoded) -> JsValue {
    let mut o = JsObject(Object::new());
    describe_message(d, &mut o);
    JsValue::from(o.0)
}

impl Default for ProtocolDecoder {
    fn default() -> Self {
        Self::new()
    }
}

/// Frame a COMMAND: `opcode` and its argument bytes (little-endian, as in the spec). Throws
/// for an unknown opcode or a wrong argument length.
#[wasm_bindgen(js_name = encodeCommand)]
pub fn encode_command(seq: u8, opcode: u8, args: &[u8]) -> Result<Vec<u8>, JsError> {
    let mut payload = vec![opcode];
    payload.extend_from_slice(args);
    match Message::read_payload(PROTOCOL_VERSION, crate::protocol::messages::msg_type::COMMAND, &payload) {
        Ok(m @ Message::Command(_)) => Ok(encode(&m, seq)),
        _ => Err(JsError::new(&format!("invalid command: opcode {opcode:#04x} with {} argument bytes", args.len()))),
    }
}

/// Frame a CAL_GET (the device answers with CALIBRATION).
#[wasm_bindgen(js_name = encodeCalGet)]
pub fn encode_cal_get(seq: u8) -> Vec<u8> {
    encode(&Message::CalGet, seq)
}

/// Frame a CAL_SET from the coefficients in wire order: accelerometer X (12, row-major
/// 4×3) and σ (3, g), gyroscope offset (3) and σ (3) in counts, magnetometer MR (9,
/// row-major) and MR0 (3) in counts (33: a format-1 block), then optionally the gyroscope
/// matrix G (9, row-major; 42 in all: a format-2 block); `flags`: bit 0 accelerometer dead
/// band, bit 1 gyroscope dead band. The coefficient CRC is computed here.
#[wasm_bindgen(js_name = encodeCalSet)]
pub fn encode_cal_set(seq: u8, cal_seq: u32, flags: u16, coefficients: &[f32]) -> Result<Vec<u8>, JsError> {
    Ok(encode(&Message::CalSet(calibration_block(cal_seq, flags, coefficients)?), seq))
}

/// A calibration block from the coefficients in wire order, with its CRC: 33 give format 1,
/// 42 (with the gyroscope matrix) format 2.
pub(crate) fn calibration_block(cal_seq: u32, flags: u16, coefficients: &[f32]) -> Result<Calibration, JsError> {
    if coefficients.len() != 33 && coefficients.len() != 42 {
        return Err(JsError::new("encodeCalSet needs 33 coefficients (format 1) or 42 (format 2)"));
    }
    let k = coefficients;
    let format_2 = k.len() == 42;
    let mut c = Calibration {
        format: if format_2 { CAL_FORMAT_GYR_MATRIX } else { CAL_FORMAT },
        seq: cal_seq,
        flags,
        acc_x: k[0..12].try_into().unwrap(),
        acc_sigma_g: k[12..15].try_into().unwrap(),
        gyr_offset: k[15..18].try_into().unwrap(),
        gyr_sigma: k[18..21].try_into().unwrap(),
        mag_mr: k[21..30].try_into().unwrap(),
        mag_mr0: k[30..33].try_into().unwrap(),
        gyr_m: if format_2 { k[33..42].try_into().unwrap() } else { IDENTITY_GYR_M },
        crc: 0,
    };
    c.crc = c.computed_crc();
    Ok(c)
}

/// Frame a command without arguments by name ("start_stream", "stop_stream", "start_log",
/// "stop_log", "save_calibration", "reboot", "get_info", "get_status").
#[wasm_bindgen(js_name = encodeSimpleCommand)]
pub fn encode_simple_command(seq: u8, name: &str) -> Result<Vec<u8>, JsError> {
    Ok(encode(&Message::Command(simple_command(name)?), seq))
}

/// A command without arguments by name.
pub(crate) fn simple_command(name: &str) -> Result<Command, JsError> {
    Ok(match name {
        "start_stream" => Command::StartStream,
        "stop_stream" => Command::StopStream,
        "start_log" => Command::StartLog,
        "stop_log" => Command::StopLog,
        "save_calibration" => Command::SaveCalibration,
        "reboot" => Command::Reboot,
        "get_info" => Command::GetInfo,
        "get_status" => Command::GetStatus,
        "self_test" => Command::SelfTest,
        _ => return Err(JsError::new(&format!("unknown command '{name}'"))),
    })
}

/// Frame SET_RATE (10–100 Hz; the device NACKs other values).
#[wasm_bindgen(js_name = encodeSetRate)]
pub fn encode_set_rate(seq: u8, rate_hz: u8) -> Vec<u8> {
    encode(&Message::Command(Command::SetRate { rate_hz }), seq)
}

/// Frame SET_NODE_ID.
#[wasm_bindgen(js_name = encodeSetNodeId)]
pub fn encode_set_node_id(seq: u8, node_id: u8) -> Vec<u8> {
    encode(&Message::Command(Command::SetNodeId { node_id }), seq)
}
