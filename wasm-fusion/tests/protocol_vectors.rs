//! The shared protocol test vectors (tests/vectors/protocol at the repository root; its README
//! says what each kind holds). Two kinds, both generated here, and checked on every run to be
//! exactly what this code produces, so they cannot drift:
//!
//! - `*.json`: wire bytes ↔ decoded messages and decoder counters, including corrupted,
//!   truncated, version-1 and extended streams. The WASM decoder (tests/web/protocol.test.ts) and
//!   the firmware's C codec (firmware/tests/test_protocol.c) check the same files.
//! - `device/*.json`: requests and the answers a device must send to each (the spec's rules for a
//!   device, as data), each from a device fresh from boot. The whole firmware on the host
//!   (firmware/tests/test_device_vectors.c) and the QEMU image (src/bin/device_link_check.rs, a
//!   `reboot` before each file) replay them.
//!
//! Regenerate after a deliberate protocol change: `UPDATE_VECTORS=1 cargo test --test protocol_vectors`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_json::{json, Value};
use wasm_fusion::protocol::describe::{messages_json, stats_json};
use wasm_fusion::protocol::encoder::{encode_into, encode_raw_into, encode_version_into};
use wasm_fusion::protocol::frame::{build_body, MAX_ENCODED_LEN, PROTOCOL_VERSION};
use wasm_fusion::protocol::le::Writer;
use wasm_fusion::protocol::messages::{
    msg_type, nack_reason, opcode, sample_flags, self_test, sim_motion, status_flags, Calibration, Command, Message,
    Nack, Reply, Status, CALIBRATION_LEN, CAL_FORMAT_GYR_MATRIX,
};
use wasm_fusion::protocol::{cobs, Decoder};
use wasm_fusion::testkit::protocol_examples::{
    all_messages, calibration, calibration_format_2, device_info, sample, status,
};

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/vectors/protocol")
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

fn payload(m: &Message) -> Vec<u8> {
    let mut w = Writer::default();
    m.write_payload(PROTOCOL_VERSION, &mut w);
    w.buf
}

fn name_of(m: &Message) -> String {
    let d = wasm_fusion::protocol::Decoded { version: PROTOCOL_VERSION, seq: 0, message: *m };
    let j: Value = serde_json::from_str(&messages_json(&[d]).compact()).unwrap();
    let t = j[0]["type"].as_str().unwrap().to_string();
    match j[0]["command"].as_str() {
        Some(c) => format!("command_{c}"),
        None => t,
    }
}

/// Build one vector: the bytes, what the decoder makes of them, and whether an encoder must
/// reproduce the bytes exactly from the first message (single valid frames only).
fn case(description: &str, bytes: Vec<u8>, encode: bool) -> Value {
    let (out, stats) = Decoder::decode_all(&bytes);
    json!({
        "description": description,
        "hex": hex(&bytes),
        "encode": encode,
        "messages": serde_json::from_str::<Value>(&messages_json(&out).compact()).unwrap(),
        "stats": serde_json::from_str::<Value>(&stats_json(&stats).compact()).unwrap(),
    })
}

fn frame(m: &Message, seq: u8) -> Vec<u8> {
    let mut v = Vec::new();
    encode_into(m, seq, &mut v);
    v
}

fn raw(version: u8, msg_type: u8, seq: u8, payload: &[u8]) -> Vec<u8> {
    let mut v = Vec::new();
    encode_raw_into(version, msg_type, seq, payload, &mut v);
    v
}

fn cases() -> BTreeMap<String, Value> {
    let mut c = BTreeMap::new();
    let msgs = all_messages();
    for (i, m) in msgs.iter().enumerate() {
        c.insert(
            format!("msg_{}", name_of(m)),
            case(&format!("one valid {} frame", name_of(m)), frame(m, 40 + i as u8), true),
        );
    }
    c.insert(
        "status_unsolicited".into(),
        case(
            "the STATUS a streaming device sends once a second: it answers no request (req_type 0)",
            frame(&Message::Status(status()), 77),
            true,
        ),
    );
    let s = Message::Sample(sample());
    let good = frame(&s, 1);

    let mut all = vec![0u8]; // an idle delimiter first, as a sender may emit
    for (i, m) in msgs.iter().enumerate() {
        encode_into(m, i as u8, &mut all);
    }
    c.insert("stream_all_messages".into(), case("every message in one stream, after an idle delimiter", all, false));

    let mut v1 = vec![0u8];
    // TIME_SYNC and SELF_TEST_RESULT are additions to version 2 (revisions 1, 2): no version-1
    // module sends them.
    let v2_only = |m: &Message| matches!(m.msg_type(), msg_type::TIME_SYNC | msg_type::SELF_TEST_RESULT);
    for (i, m) in msgs.iter().enumerate().filter(|(_, m)| !v2_only(m)) {
        encode_version_into(m, 1, i as u8, &mut v1);
    }
    c.insert(
        "version_1_messages".into(),
        case(
            "every message in version-1 frames, as a version-1 module or SD card has them: no reply fields before \
             STATUS, DEVICE_INFO, CALIBRATION and CAL_ACK, no protocol_revision (both read as 0)",
            v1,
            false,
        ),
    );

    let mut b = vec![0x13, 0x37, 0x00, 0xff, 0xfe, 0x01, 0x02, 0x00, 0x42];
    b.extend_from_slice(&[0u8]);
    b.extend_from_slice(&good);
    c.insert(
        "garbage_then_frame".into(),
        case("line noise, then a valid sample: the decoder resynchronises", b, false),
    );

    let mut body = build_body(PROTOCOL_VERSION, msg_type::SAMPLE, 1, &payload(&s));
    body[10] ^= 0x04; // one bit flipped after the CRC was computed
    let mut b = Vec::new();
    cobs::encode(&body, &mut b);
    b.push(0);
    b.extend_from_slice(&good);
    c.insert("bad_crc".into(), case("a sample with one bit flipped (CRC mismatch), then a valid sample", b, false));

    let mut b = good[..good.len() / 2].to_vec();
    b.push(0);
    b.extend_from_slice(&good);
    c.insert(
        "truncated_mid_frame".into(),
        case("the first half of a sample, a delimiter, then a valid sample", b, false),
    );

    let mut b = good.clone();
    b.extend_from_slice(&good[..20]);
    c.insert(
        "truncated_at_end".into(),
        case("a valid sample, then a partial frame still waiting for its delimiter", b, false),
    );

    let mut b = vec![0x41u8; MAX_ENCODED_LEN + 40];
    b.push(0);
    b.extend_from_slice(&good);
    c.insert(
        "oversize".into(),
        case(
            "a block longer than the longest frame (248 bytes), then a valid sample: the run is counted when its \
             delimiter comes",
            b,
            false,
        ),
    );
    let mut b = good.clone();
    b.extend(vec![0x41u8; MAX_ENCODED_LEN + 40]);
    c.insert(
        "oversize_unterminated".into(),
        case(
            "a valid sample, then a run longer than any frame with no delimiter yet: not counted (it is counted when \
             its delimiter comes)",
            b,
            false,
        ),
    );
    let mut b = vec![0x41u8; MAX_ENCODED_LEN];
    b.push(0);
    c.insert(
        "longest_block_is_not_oversize".into(),
        case(
            "a block of exactly 248 bytes (the longest frame's length): not oversize; it fails as COBS instead",
            b,
            false,
        ),
    );

    let mut b = raw(3, msg_type::SAMPLE, 1, &payload(&s));
    b.extend(raw(0, msg_type::SAMPLE, 2, &payload(&s)));
    b.extend(raw(255, msg_type::COMMAND, 3, &[opcode::GET_INFO]));
    c.insert(
        "bad_version".into(),
        case("frames of protocol versions 3, 0 and 255: no decoder of versions 1 and 2 reads them", b, false),
    );

    c.insert(
        "unknown_type".into(),
        case(
            "a frame of unknown type 0x7f: dropped and counted, the stream goes on",
            raw(2, 0x7f, 3, &[1, 2, 3]),
            false,
        ),
    );
    c.insert(
        "unknown_command".into(),
        case("a command with unknown opcode 0x55", raw(2, msg_type::COMMAND, 4, &[0x55, 1]), false),
    );

    let mut b = raw(2, msg_type::SAMPLE, 5, &payload(&s)[..46]); // a device→host payload one byte short
    b.extend(raw(2, msg_type::COMMAND, 6, &[opcode::SET_RATE])); // set_rate without its argument
    b.extend(raw(2, msg_type::COMMAND, 7, &[])); // command without opcode
    b.extend(raw(2, msg_type::CAL_GET, 8, &[0])); // a host→device payload one byte long
    b.extend(raw(2, msg_type::COMMAND, 9, &[opcode::SET_RATE, 50, 0]));
    let mut cal_set = payload(&Message::CalSet(calibration()));
    cal_set.push(0);
    b.extend(raw(2, msg_type::CAL_SET, 10, &cal_set));
    let mut st = payload(&Message::Status(status()));
    st.truncate(26); // the version-1 length in a version-2 frame
    b.extend(raw(2, msg_type::STATUS, 11, &st));
    c.insert(
        "bad_length".into(),
        case(
            "payloads of the wrong length: a sample one byte short, set_rate without or with an extra argument byte, \
             a command without opcode, a CAL_GET and a CAL_SET one byte long (requests have their exact length), a \
             version-2 STATUS of the version-1 length",
            b,
            false,
        ),
    );

    let mut b = Vec::new();
    let mut p = payload(&Message::Status(status()));
    p.extend_from_slice(&[0xAA, 0xBB, 0xCC, 0xDD]);
    b.extend(raw(2, msg_type::STATUS, 12, &p));
    let mut p = payload(&Message::DeviceInfo(device_info()));
    p.extend_from_slice(&[7, 7]);
    b.extend(raw(2, msg_type::DEVICE_INFO, 13, &p));
    let mut p = payload(&s);
    p.push(1);
    b.extend(raw(2, msg_type::SAMPLE, 14, &p));
    c.insert(
        "longer_payloads_are_read".into(),
        case(
            "a STATUS with 4, a DEVICE_INFO with 2 and a SAMPLE with 1 byte beyond their layouts (fields a later \
             revision appends): read as usual, the extra bytes ignored",
            b,
            false,
        ),
    );

    let mut b = Vec::new();
    cobs::encode(&[1, 2, 3, 4, 5, 6], &mut b);
    b.push(0);
    b.extend_from_slice(&[0x01, 0x00]); // a lone COBS code byte: an empty body
    c.insert(
        "too_short".into(),
        case("blocks shorter than header + CRC: a 6-byte body, then a lone 01 (an empty body)", b, false),
    );

    let b = vec![0x05, 0x11, 0x22, 0x00, 0x02, 0x01, 0x00];
    c.insert("bad_cobs".into(), case("COBS code bytes pointing past the delimiter", b, false));

    c.insert("empty_frames".into(), case("delimiters only: idle, no error", vec![0, 0, 0, 0], false));

    // Each block fails more than one check: only the first, in the order of docs/protocol.md, counts.
    let mut b = vec![0x41u8; MAX_ENCODED_LEN + 1]; // oversize and not valid COBS → oversize
    b.push(0);
    let mut body = build_body(3, msg_type::SAMPLE, 1, &payload(&s)); // version 3 and a wrong CRC → crc_errors
    body[12] ^= 0x01;
    cobs::encode(&body, &mut b);
    b.push(0);
    b.extend(raw(3, 0x7f, 2, &[1, 2])); // version 3 and an unknown type → bad_version
    b.extend(raw(2, 0x7f, 3, &[])); // unknown type (no length to check) → unknown_type
    b.extend(raw(2, msg_type::COMMAND, 4, &[0x55, 1, 2, 3])); // unknown opcode, any length → unknown_command
    cobs::encode(&[9, 0x7f, 5, 0, 0, 0], &mut b); // 6 bytes: too short (version and CRC not looked at)
    b.push(0);
    c.insert(
        "first_failing_check_counts".into(),
        case(
            "blocks with two faults each, counted once under the first check they fail: oversize before COBS, CRC \
             before version, version before type, type before length, opcode before length, length of the body \
             before everything in it",
            b,
            false,
        ),
    );

    let mut cal = calibration();
    cal.acc_x[11] += 0.001; // coefficients changed, CRC not updated
    c.insert(
        "cal_set_bad_coefficient_crc".into(),
        case(
            "a CAL_SET whose coefficient CRC does not match (a valid frame: the device NACKs it)",
            frame(&Message::CalSet(cal), 9),
            true,
        ),
    );
    let mut later = calibration();
    later.format = 3;
    later.crc = later.computed_crc();
    c.insert(
        "calibration_unknown_format".into(),
        case(
            "a CALIBRATION of format 3 (not this edition's; read with format 1's layout): it decodes, and a host must \
             not apply it",
            frame(&Message::Calibration { reply: Reply::to(30, msg_type::CAL_GET, 0), block: later }, 31),
            true,
        ),
    );

    let gyr = calibration_format_2();
    c.insert(
        "msg_cal_set_format_2".into(),
        case(
            "a CAL_SET of format 2: format 1's fields, the gyroscope matrix gyr_m, the CRC (180 bytes)",
            frame(&Message::CalSet(gyr), 12),
            true,
        ),
    );
    c.insert(
        "msg_calibration_format_2".into(),
        case(
            "a CALIBRATION of format 2 answering a CAL_GET",
            frame(&Message::Calibration { reply: Reply::to(32, msg_type::CAL_GET, 0), block: gyr }, 33),
            true,
        ),
    );
    let mut short = payload(&Message::CalSet(gyr));
    short.truncate(CALIBRATION_LEN);
    let mut b = raw(2, msg_type::CAL_SET, 14, &short);
    let mut long = payload(&Message::CalSet(calibration()));
    long.extend([0; 36]);
    b.extend(raw(2, msg_type::CAL_SET, 15, &long));
    c.insert(
        "cal_set_length_of_its_format".into(),
        case(
            "a CAL_SET of format 2 cut to format 1's 144 bytes, and one of format 1 in 180 bytes: the block's \
             length follows its format (bad_length)",
            b,
            false,
        ),
    );

    let tumble = Message::Command(Command::SimSetMotion { profile: sim_motion::TUMBLE, rate_dps: 120.0 });
    c.insert(
        "msg_command_sim_set_motion_tumble".into(),
        case("one valid command_sim_set_motion frame, profile 3 (tumble)", frame(&tumble, 11), true),
    );
    let reverse = Message::Command(Command::SimSetMotion { profile: sim_motion::SPIN_Z, rate_dps: -45.0 });
    c.insert(
        "msg_command_sim_set_motion_negative_rate".into(),
        case("sim_set_motion spinning the other way: rate_dps is signed", frame(&reverse, 13), true),
    );
    let not_unit = Message::Command(Command::SimSetPose { quat_wxyz: [1.02, 0.0, 0.0, f32::NAN] });
    c.insert(
        "sim_set_pose_not_unit".into(),
        case(
            "a sim_set_pose whose quaternion is not finite and not unit (a valid frame: the device NACKs it \
             bad_argument); the NaN is JSON null, encoded as the quiet NaN 0x7fc00000",
            frame(&not_unit, 12),
            true,
        ),
    );

    let odd = Status { sd_state: 7, ..status() };
    c.insert(
        "status_unknown_sd_state".into(),
        case(
            "a STATUS with an sd_state this edition does not name: JSON gives the number",
            frame(&Message::Status(odd), 14),
            true,
        ),
    );
    let odd = Nack { reply: Reply::to(3, msg_type::COMMAND, opcode::START_LOG), reason: 42 };
    c.insert(
        "nack_unknown_reason".into(),
        case(
            "a NACK with a reason this edition does not name: JSON gives the number",
            frame(&Message::Nack(odd), 15),
            true,
        ),
    );
    let mut p = payload(&Message::Status(status()));
    p[3 + 10] = 0xFF; // power byte: reserved bits 2–7 set
    c.insert(
        "status_power_reserved_bits".into(),
        case(
            "a STATUS whose power byte has the reserved bits 2–7 set: JSON keeps bits 0 and 1 only",
            raw(2, msg_type::STATUS, 16, &p),
            false,
        ),
    );

    // SD log files: the header frames, then samples, exactly as the firmware writes them.
    let header = |version: u8, b: &mut Vec<u8>| {
        let start = msgs.iter().find(|m| matches!(m, Message::LogStart(_))).unwrap();
        b.push(0);
        encode_version_into(start, version, 0, b);
        let mut info = device_info();
        if version == 1 {
            info.protocol_version = 1;
            info.fw_version = [0, 1, 0];
        }
        encode_version_into(&Message::DeviceInfo(info), version, 1, b);
        encode_version_into(&Message::Calibration { reply: Reply::NONE, block: calibration() }, version, 2, b);
        for k in 0..3u8 {
            let mut x = sample();
            x.t_us += 10_000 * k as u64;
            x.flags |= sample_flags::LOGGING;
            encode_version_into(&Message::Sample(x), version, 3 + k, b);
        }
        encode_version_into(&Message::Status(status()), version, 6, b);
    };
    let mut b = Vec::new();
    header(2, &mut b);
    // A beacon's TIME_SYNC, as logged while connected (revision 1).
    let sync = msgs.iter().find(|m| matches!(m, Message::TimeSync(_))).unwrap();
    encode_into(sync, 7, &mut b);
    c.insert(
        "log_file".into(),
        case(
            "an SD log file: 0x00, log_start (with its session_id), device_info, calibration, samples, a status, the \
             time_sync of a beacon",
            b,
            false,
        ),
    );
    let start = msgs.iter().find(|m| matches!(m, Message::LogStart(_))).unwrap();
    let mut p = payload(start);
    p.truncate(wasm_fusion::protocol::messages::LOG_START_BASE_LEN);
    c.insert(
        "log_start_revision_0".into(),
        case(
            "a version-2 LOG_START of firmware before revision 1: 12 bytes, no session_id (read as 0)",
            raw(2, msg_type::LOG_START, 0, &p),
            false,
        ),
    );
    let self_test_msg = msgs.iter().find(|m| matches!(m, Message::SelfTestResult(_))).unwrap();
    let mut p = payload(self_test_msg);
    p.truncate(3 + self_test::ITEMS_FIRST_RELEASE * self_test::ITEM_LEN);
    c.insert(
        "self_test_result_first_release".into(),
        case(
            "a SELF_TEST_RESULT of firmware before rn41_version_x100: 98 bytes, 19 items (the rest not checked)",
            raw(2, msg_type::SELF_TEST_RESULT, 0, &p),
            false,
        ),
    );
    let mut b = Vec::new();
    header(1, &mut b);
    c.insert(
        "log_file_version_1".into(),
        case("an SD log file written by version-1 firmware: the same frames in version 1", b, false),
    );
    c
}

// --- Device vectors: requests and the answers a device must send ---------------------------

/// An expected answer: these fields must have these values (a subset of the message's JSON form;
/// a `{"set": m, "clear": n}` object for a number means those bits set and those clear).
fn answer(kind: &str, req_seq: u8, req_type: u8, opcode: u8, more: Value) -> Value {
    let mut v =
        json!({"type": kind, "version": PROTOCOL_VERSION, "req_seq": req_seq, "req_type": req_type, "opcode": opcode});
    for (k, x) in more.as_object().unwrap() {
        v[k] = x.clone();
    }
    v
}

fn ack(req_seq: u8, op: u8) -> Value {
    answer("ack", req_seq, msg_type::COMMAND, op, json!({}))
}

fn nack(req_seq: u8, req_type: u8, op: u8, reason: u8) -> Value {
    answer("nack", req_seq, req_type, op, json!({"reason": nack_reason::NAMES[reason as usize]}))
}

fn bits(set: u16, clear: u16) -> Value {
    json!({"set": set, "clear": clear})
}

/// A device vector under construction: steps of bytes sent and answers expected.
struct Exchange {
    steps: Vec<Value>,
}

impl Exchange {
    fn new() -> Self {
        Self { steps: Vec::new() }
    }
    /// Send `bytes`; the device's answers (ACK, NACK, or a message answering a request) must be
    /// `expect`, in this order, and no other.
    fn send(&mut self, note: &str, bytes: Vec<u8>, expect: Vec<Value>) -> &mut Self {
        self.steps.push(json!({"note": note, "send": hex(&bytes), "expect": expect}));
        self
    }
    /// The same, and the first SAMPLE after the answers must match `sample`.
    fn send_then_sample(&mut self, note: &str, bytes: Vec<u8>, expect: Vec<Value>, sample: Value) -> &mut Self {
        self.steps.push(json!({"note": note, "send": hex(&bytes), "expect": expect, "sample": sample}));
        self
    }
    fn done(&mut self, description: &str) -> Value {
        json!({"description": description, "steps": std::mem::take(&mut self.steps)})
    }
}

fn cmd(c: Command, seq: u8) -> Vec<u8> {
    frame(&Message::Command(c), seq)
}

/// The calibration that undoes the simulated sensor's scale (counts → g, a unit field).
fn true_calibration(cal_seq: u32) -> Calibration {
    let mut c = Calibration::identity();
    c.seq = cal_seq;
    c.acc_x = [0.061e-3, 0.0, 0.0, 0.0, 0.061e-3, 0.0, 0.0, 0.0, 0.061e-3, 0.0, 0.0, 0.0];
    let k = 0.08e-3 / 0.4561;
    c.mag_mr = [k, 0.0, 0.0, 0.0, k, 0.0, 0.0, 0.0, k];
    c.crc = c.computed_crc();
    c
}

fn device_cases() -> BTreeMap<String, Value> {
    use msg_type::{CALIBRATION, CAL_GET, CAL_SET, COMMAND};
    use opcode::*;
    let mut c = BTreeMap::new();
    let streaming = status_flags::STREAMING;

    let cal = true_calibration(7);
    let mut three = cmd(Command::GetInfo, 20);
    three.extend(cmd(Command::GetStatus, 21));
    three.extend(frame(&Message::CalGet, 22));
    c.insert(
        "answers_name_their_request".into(),
        Exchange::new()
            .send(
                "get_info: DEVICE_INFO answering it",
                cmd(Command::GetInfo, 10),
                vec![answer(
                    "device_info",
                    10,
                    COMMAND,
                    GET_INFO,
                    json!({"protocol_version": 2, "protocol_revision": 2, "max_rate_hz": 100}),
                )],
            )
            .send(
                "get_status: STATUS answering it (a fresh device: not streaming, 100 Hz, node 0)",
                cmd(Command::GetStatus, 11),
                vec![answer(
                    "status",
                    11,
                    COMMAND,
                    GET_STATUS,
                    json!({"flags": bits(0, streaming | status_flags::LOGGING), "rate_hz": 100, "node_id": 0, "samples_dropped": 0, "rx_errors": 0}),
                )],
            )
            .send(
                "CAL_GET: CALIBRATION answering it (opcode 0: not a command)",
                frame(&Message::CalGet, 12),
                vec![answer("calibration", 12, CAL_GET, 0, json!({"format": 1, "crc_ok": true}))],
            )
            .send("start_stream: ACK", cmd(Command::StartStream, 13), vec![ack(13, START_STREAM)])
            .send(
                "get_status while streaming: the answer is told from the periodic STATUS by req_seq",
                cmd(Command::GetStatus, 14),
                vec![answer("status", 14, COMMAND, GET_STATUS, json!({"flags": bits(streaming, 0)}))],
            )
            .send("start_stream again: ACK (idempotent)", cmd(Command::StartStream, 15), vec![ack(15, START_STREAM)])
            .send("stop_stream: ACK", cmd(Command::StopStream, 16), vec![ack(16, STOP_STREAM)])
            .send(
                "CAL_SET: CAL_ACK answering it, with the host's cal_seq and the block's CRC",
                frame(&Message::CalSet(cal), 17),
                vec![answer("cal_ack", 17, CAL_SET, 0, json!({"cal_seq": 7, "crc": cal.crc}))],
            )
            .send("set_rate 50: ACK", cmd(Command::SetRate { rate_hz: 50 }, 18), vec![ack(18, SET_RATE)])
            .send("set_node_id 3: ACK", cmd(Command::SetNodeId { node_id: 3 }, 19), vec![ack(19, SET_NODE_ID)])
            .send(
                "three requests in one write: three answers, in order, each naming its request",
                three,
                vec![
                    answer("device_info", 20, COMMAND, GET_INFO, json!({"node_id": 3})),
                    answer("status", 21, COMMAND, GET_STATUS, json!({"rate_hz": 50, "node_id": 3})),
                    answer("calibration", 22, CAL_GET, 0, json!({"cal_seq": 7, "crc": cal.crc, "acc_x": cal.acc_x})),
                ],
            )
            .send("stop_log without a log open: ACK (idempotent)", cmd(Command::StopLog, 23), vec![ack(23, STOP_LOG)])
            .done("every request gets one answer that names it (req_seq, req_type, opcode); a device fresh from boot"),
    );

    let host_t_us = 1_765_962_000_123_456u64;
    c.insert(
        "time_sync".into(),
        Exchange::new()
            .send(
                "time_beacon: TIME_SYNC answering it, the host's clock echoed as sent",
                cmd(Command::TimeBeacon { host_t_us }, 30),
                vec![answer("time_sync", 30, COMMAND, TIME_BEACON, json!({"host_t_us": host_t_us}))],
            )
            .send(
                "a second beacon while streaming: answered in turn",
                {
                    let mut b = cmd(Command::StartStream, 31);
                    b.extend(cmd(Command::TimeBeacon { host_t_us: host_t_us + 1_000_000 }, 32));
                    b
                },
                vec![
                    ack(31, START_STREAM),
                    answer("time_sync", 32, COMMAND, TIME_BEACON, json!({"host_t_us": host_t_us + 1_000_000})),
                ],
            )
            .send("stop_stream", cmd(Command::StopStream, 33), vec![ack(33, STOP_STREAM)])
            .send(
                "start_log_session without an SD card: NACK sd_error, as start_log",
                cmd(Command::StartLogSession { session_id: 0x5EC0_0001 }, 34),
                vec![nack(34, COMMAND, START_LOG_SESSION, nack_reason::SD_ERROR)],
            )
            .send(
                "sim_set_clock_ppm 40 (test-only): ACK",
                cmd(Command::SimSetClockPpm { ppm: 40.0 }, 35),
                vec![ack(35, SIM_SET_CLOCK_PPM)],
            )
            .send(
                "sim_set_clock_ppm beyond ±1000: NACK bad_argument",
                cmd(Command::SimSetClockPpm { ppm: 1500.0 }, 36),
                vec![nack(36, COMMAND, SIM_SET_CLOCK_PPM, nack_reason::BAD_ARGUMENT)],
            )
            .send(
                "sim_set_clock_ppm NaN: NACK bad_argument",
                cmd(Command::SimSetClockPpm { ppm: f32::NAN }, 37),
                vec![nack(37, COMMAND, SIM_SET_CLOCK_PPM, nack_reason::BAD_ARGUMENT)],
            )
            .send(
                "sim_set_clock_ppm 0: ACK (the crystal's own rate again)",
                cmd(Command::SimSetClockPpm { ppm: 0.0 }, 38),
                vec![ack(38, SIM_SET_CLOCK_PPM)],
            )
            .done("time sync (revision 1): every time_beacon is answered by a TIME_SYNC naming it; the test-only clock rate"),
    );

    // The chip's items hold on the host and in QEMU alike; the battery (QEMU: no ADC), the SD card
    // (QEMU: no slot) and the calibration slots (QEMU: kept across the reboot before each file)
    // differ, so they are left to the host tests (firmware/tests/test_device.c).
    let pass = 1;
    c.insert(
        "self_test".into(),
        Exchange::new()
            .send(
                "self_test (revision 2): SELF_TEST_RESULT answering it; the simulated chip passes its own self-test",
                cmd(Command::SelfTest, 40),
                vec![answer(
                    "self_test_result",
                    40,
                    COMMAND,
                    SELF_TEST,
                    json!({
                        "g_who_am_i_result": pass, "g_who_am_i": 0xD4, "xm_who_am_i_result": pass, "xm_who_am_i": 0x49,
                        "acc_st_x_mg_result": pass, "acc_st_y_mg_result": pass, "acc_st_z_mg_result": pass,
                        "gyr_st_x_mdps_result": pass, "gyr_st_y_mdps_result": pass, "gyr_st_z_mdps_result": pass,
                        "mag_field_mgauss_result": pass, "charger_pins_result": pass, "rn41_baud": 115_200,
                    }),
                )],
            )
            .send_then_sample(
                "start_stream after it: ACK, and the samples come without the self-test's deflection",
                cmd(Command::StartStream, 41),
                vec![ack(41, START_STREAM)],
                json!({"flags": bits(sample_flags::SIMULATED, 0)}),
            )
            .send("stop_stream", cmd(Command::StopStream, 42), vec![ack(42, STOP_STREAM)])
            .done("the self-test (revision 2): every item with its result and measured value, in one answer"),
    );

    let mut identity = Calibration::identity();
    identity.seq = 5;
    identity.crc = identity.computed_crc();
    let cal_default = status_flags::CAL_DEFAULT;
    let unsaved = status_flags::CAL_UNSAVED;
    c.insert(
        "calibration_flags".into(),
        Exchange::new()
            .send(
                "fresh from boot with nothing in flash: the default set, nothing unsaved",
                cmd(Command::GetStatus, 1),
                vec![answer("status", 1, COMMAND, GET_STATUS, json!({"flags": bits(cal_default, unsaved)}))],
            )
            .send_then_sample(
                "streaming with the default set: samples not flagged calibrated",
                cmd(Command::StartStream, 2),
                vec![ack(2, START_STREAM)],
                json!({"flags": bits(0, sample_flags::CALIBRATED)}),
            )
            .send("stop_stream", cmd(Command::StopStream, 3), vec![ack(3, STOP_STREAM)])
            .send(
                "CAL_SET of a converting set: in force, cal_seq kept as sent",
                frame(&Message::CalSet(cal), 4),
                vec![answer("cal_ack", 4, CAL_SET, 0, json!({"cal_seq": 7, "crc": cal.crc}))],
            )
            .send(
                "not the default set any more, and not saved",
                cmd(Command::GetStatus, 5),
                vec![answer("status", 5, COMMAND, GET_STATUS, json!({"flags": bits(unsaved, cal_default)}))],
            )
            .send_then_sample(
                "samples flagged calibrated",
                cmd(Command::StartStream, 6),
                vec![ack(6, START_STREAM)],
                json!({"flags": bits(sample_flags::CALIBRATED, 0)}),
            )
            .send("stop_stream", cmd(Command::StopStream, 7), vec![ack(7, STOP_STREAM)])
            .send(
                "CAL_SET of the identity set: accepted",
                frame(&Message::CalSet(identity), 8),
                vec![answer("cal_ack", 8, CAL_SET, 0, json!({"cal_seq": 5, "crc": identity.crc}))],
            )
            .send(
                "the identity converts nothing: the default flag again, and unsaved",
                cmd(Command::GetStatus, 9),
                vec![answer("status", 9, COMMAND, GET_STATUS, json!({"flags": bits(cal_default | unsaved, 0)}))],
            )
            .send_then_sample(
                "samples not flagged calibrated",
                cmd(Command::StartStream, 10),
                vec![ack(10, START_STREAM)],
                json!({"flags": bits(0, sample_flags::CALIBRATED)}),
            )
            .send("stop_stream", cmd(Command::StopStream, 11), vec![ack(11, STOP_STREAM)])
            .send(
                "CAL_GET: the identity set with the host's cal_seq",
                frame(&Message::CalGet, 12),
                vec![answer(
                    "calibration",
                    12,
                    CAL_GET,
                    0,
                    json!({"cal_seq": 5, "acc_x": identity.acc_x, "mag_mr": identity.mag_mr, "crc": identity.crc}),
                )],
            )
            .done(
                "SAMPLE flag 0 and STATUS flag 3 say whether the set in force converts the accelerometer or the \
                 magnetometer (not whether a set was loaded); STATUS flag 10 says it came from a CAL_SET not saved",
            ),
    );

    // Format 2 carries the gyroscope matrix G; the device keeps the format it was sent, and a
    // format-1 set is answered exactly as before (no G on the wire).
    let mut gyr = cal;
    gyr.format = CAL_FORMAT_GYR_MATRIX;
    gyr.seq = 9;
    gyr.gyr_m = [1.025, 0.0087, -0.0052, -0.0061, 0.98, 0.0079, 0.0044, -0.0093, 1.01];
    gyr.crc = gyr.computed_crc();
    let mut gyr_cut = payload(&Message::CalSet(gyr));
    gyr_cut.truncate(CALIBRATION_LEN);
    c.insert(
        "calibration_format_2".into(),
        Exchange::new()
            .send(
                "CAL_SET of format 2 (180 bytes): in force, CAL_ACK with its CRC",
                frame(&Message::CalSet(gyr), 50),
                vec![answer("cal_ack", 50, CAL_SET, 0, json!({"cal_seq": 9, "crc": gyr.crc}))],
            )
            .send(
                "CAL_GET: the format-2 block as sent, gyr_m included",
                frame(&Message::CalGet, 51),
                vec![answer(
                    "calibration",
                    51,
                    CAL_GET,
                    0,
                    // gyr_m as the JSON form writes f32 (the shortest decimal that reads back the same).
                    json!({"format": 2, "cal_seq": 9, "gyr_m": gyr.gyr_m.map(|v| v.to_string().parse::<f64>().unwrap()), "acc_x": gyr.acc_x, "crc_ok": true}),
                )],
            )
            .send(
                "a format-2 block cut to format 1's 144 bytes: NACK bad_length, the set in force kept",
                raw(2, CAL_SET, 52, &gyr_cut),
                vec![nack(52, CAL_SET, 0, nack_reason::BAD_LENGTH)],
            )
            .send(
                "CAL_SET of format 1 after it: answered as before, with the format-1 block's CRC",
                frame(&Message::CalSet(cal), 53),
                vec![answer("cal_ack", 53, CAL_SET, 0, json!({"cal_seq": 7, "crc": cal.crc}))],
            )
            .send(
                "CAL_GET: format 1 again",
                frame(&Message::CalGet, 54),
                vec![answer("calibration", 54, CAL_GET, 0, json!({"format": 1, "cal_seq": 7, "crc_ok": true}))],
            )
            .done(
                "calibration format 2 (the gyroscope's sensitivity/misalignment matrix): accepted, kept and answered in \
                 its format; a format-1 push is answered as before",
            ),
    );

    // save_calibration numbers the set: the newest cal_seq in flash + 1 (an empty flash counts 0),
    // whatever the host sent; the set in force takes that number and its new CRC.
    let mut saved1 = cal;
    saved1.seq = 1;
    saved1.crc = saved1.computed_crc();
    let mut saved2 = cal;
    saved2.seq = 2;
    saved2.crc = saved2.computed_crc();
    c.insert(
        "saving".into(),
        Exchange::new()
            .send(
                "CAL_SET with cal_seq 7: in force as sent",
                frame(&Message::CalSet(cal), 1),
                vec![answer("cal_ack", 1, CAL_SET, 0, json!({"cal_seq": 7, "crc": cal.crc}))],
            )
            .send(
                "save_calibration: ACK after the flash write",
                cmd(Command::SaveCalibration, 2),
                vec![ack(2, SAVE_CALIBRATION)],
            )
            .send(
                "CAL_GET: the saved set numbered 1 (empty flash + 1, not the host's 7), its CRC recomputed",
                frame(&Message::CalGet, 3),
                vec![answer("calibration", 3, CAL_GET, 0, json!({"cal_seq": 1, "crc": saved1.crc, "crc_ok": true}))],
            )
            .send(
                "saved: neither unsaved nor default",
                cmd(Command::GetStatus, 4),
                vec![answer("status", 4, COMMAND, GET_STATUS, json!({"flags": bits(0, unsaved | cal_default)}))],
            )
            .send(
                "save_calibration again: ACK (the same set, the next number)",
                cmd(Command::SaveCalibration, 5),
                vec![ack(5, SAVE_CALIBRATION)],
            )
            .send(
                "CAL_GET: cal_seq 2",
                frame(&Message::CalGet, 6),
                vec![answer("calibration", 6, CAL_GET, 0, json!({"cal_seq": 2, "crc": saved2.crc}))],
            )
            .done(
                "save_calibration writes the set in force to flash and numbers it: the newest cal_seq stored + 1 \
                 (the host's cal_seq is kept only until then); STATUS flag 10 clears",
            ),
    );

    let mut bad_crc = cal;
    bad_crc.crc ^= 1;
    let mut format3 = cal;
    format3.format = 3;
    format3.crc = format3.computed_crc();
    let mut nan = cal;
    nan.mag_mr0[1] = f32::NAN;
    nan.crc = nan.computed_crc();
    let mut cal_set_long = payload(&Message::CalSet(cal));
    cal_set_long.push(0);
    let sample_to_device = frame(&Message::Sample(sample()), 40);
    let ack_to_device = frame(&Message::Ack(Reply::to(1, COMMAND, START_STREAM)), 41);
    let status_to_device = frame(&Message::Status(status()), 42);
    let calibration_to_device = frame(&Message::Calibration { reply: Reply::NONE, block: cal }, 43);
    let log_start_to_device = frame(&all_messages()[3], 44);
    c.insert(
        "refusals".into(),
        Exchange::new()
            .send(
                "set_rate 5 Hz (below 10): NACK bad_argument",
                cmd(Command::SetRate { rate_hz: 5 }, 30),
                vec![nack(30, COMMAND, SET_RATE, nack_reason::BAD_ARGUMENT)],
            )
            .send(
                "set_rate 101 Hz: NACK bad_argument",
                cmd(Command::SetRate { rate_hz: 101 }, 31),
                vec![nack(31, COMMAND, SET_RATE, nack_reason::BAD_ARGUMENT)],
            )
            .send(
                "an unknown opcode: NACK unknown_command, the opcode echoed",
                raw(2, COMMAND, 32, &[0x55]),
                vec![nack(32, COMMAND, 0x55, nack_reason::UNKNOWN_COMMAND)],
            )
            .send(
                "the retired opcode 0x81: NACK unknown_command",
                raw(2, COMMAND, 33, &[0x81]),
                vec![nack(33, COMMAND, 0x81, nack_reason::UNKNOWN_COMMAND)],
            )
            .send(
                "an unknown type: NACK unknown_type",
                raw(2, 0x7f, 34, &[1, 2, 3]),
                vec![nack(34, 0x7f, 0, nack_reason::UNKNOWN_TYPE)],
            )
            .send(
                "set_rate without its argument: NACK bad_length",
                raw(2, COMMAND, 35, &[SET_RATE]),
                vec![nack(35, COMMAND, SET_RATE, nack_reason::BAD_LENGTH)],
            )
            .send(
                "set_rate with one byte too many: NACK bad_length (requests have their exact length)",
                raw(2, COMMAND, 36, &[SET_RATE, 50, 0]),
                vec![nack(36, COMMAND, SET_RATE, nack_reason::BAD_LENGTH)],
            )
            .send(
                "a COMMAND without opcode: NACK bad_length, opcode 0",
                raw(2, COMMAND, 37, &[]),
                vec![nack(37, COMMAND, 0, nack_reason::BAD_LENGTH)],
            )
            .send(
                "a CAL_SET one byte long: NACK bad_length",
                raw(2, CAL_SET, 38, &cal_set_long),
                vec![nack(38, CAL_SET, 0, nack_reason::BAD_LENGTH)],
            )
            .send(
                "device→host types sent to the device: NACK not_supported (SAMPLE, ACK, STATUS, CALIBRATION, \
                 LOG_START)",
                [sample_to_device, ack_to_device, status_to_device, calibration_to_device, log_start_to_device]
                    .concat(),
                vec![
                    nack(40, msg_type::SAMPLE, 0, nack_reason::NOT_SUPPORTED),
                    nack(41, msg_type::ACK, 0, nack_reason::NOT_SUPPORTED),
                    nack(42, msg_type::STATUS, 0, nack_reason::NOT_SUPPORTED),
                    nack(43, CALIBRATION, 0, nack_reason::NOT_SUPPORTED),
                    nack(44, msg_type::LOG_START, 0, nack_reason::NOT_SUPPORTED),
                ],
            )
            .send(
                "CAL_SET whose coefficient CRC is wrong: NACK bad_cal_crc",
                frame(&Message::CalSet(bad_crc), 45),
                vec![nack(45, CAL_SET, 0, nack_reason::BAD_CAL_CRC)],
            )
            .send(
                "CAL_SET of format 3, not this edition's (CRC right, format 1's length): NACK bad_argument",
                frame(&Message::CalSet(format3), 46),
                vec![nack(46, CAL_SET, 0, nack_reason::BAD_ARGUMENT)],
            )
            .send(
                "CAL_SET with a NaN coefficient (CRC right): NACK bad_argument",
                frame(&Message::CalSet(nan), 47),
                vec![nack(47, CAL_SET, 0, nack_reason::BAD_ARGUMENT)],
            )
            .send(
                "the refused sets left the set in force alone: CAL_GET gives the default set",
                frame(&Message::CalGet, 48),
                vec![answer(
                    "calibration",
                    48,
                    CAL_GET,
                    0,
                    json!({"cal_seq": 0, "acc_x": Calibration::identity().acc_x}),
                )],
            )
            .send(
                "sim_set_motion with an unknown profile: NACK bad_argument",
                cmd(Command::SimSetMotion { profile: 9, rate_dps: 10.0 }, 49),
                vec![nack(49, COMMAND, SIM_SET_MOTION, nack_reason::BAD_ARGUMENT)],
            )
            .send(
                "sim_set_motion at 2001 °/s: NACK bad_argument",
                cmd(Command::SimSetMotion { profile: sim_motion::SPIN_Z, rate_dps: 2001.0 }, 50),
                vec![nack(50, COMMAND, SIM_SET_MOTION, nack_reason::BAD_ARGUMENT)],
            )
            .send(
                "sim_set_motion at −45 °/s: ACK (the rate is signed)",
                cmd(Command::SimSetMotion { profile: sim_motion::SPIN_Z, rate_dps: -45.0 }, 51),
                vec![ack(51, SIM_SET_MOTION)],
            )
            .send(
                "sim_set_pose |q| = 1.02: NACK bad_argument",
                cmd(Command::SimSetPose { quat_wxyz: [1.02, 0.0, 0.0, 0.0] }, 52),
                vec![nack(52, COMMAND, SIM_SET_POSE, nack_reason::BAD_ARGUMENT)],
            )
            .send(
                "start_log without an SD card (the simulated builds have none): NACK sd_error",
                cmd(Command::StartLog, 53),
                vec![nack(53, COMMAND, START_LOG, nack_reason::SD_ERROR)],
            )
            .send(
                "sim_set_motion turn (profile 4, later poses turn there) at 180 °/s: ACK",
                cmd(Command::SimSetMotion { profile: sim_motion::TURN, rate_dps: 180.0 }, 54),
                vec![ack(54, SIM_SET_MOTION)],
            )
            .send(
                "sim_set_motion profile 6, past the last one (tap): NACK bad_argument",
                cmd(Command::SimSetMotion { profile: sim_motion::TAP + 1, rate_dps: 10.0 }, 55),
                vec![nack(55, COMMAND, SIM_SET_MOTION, nack_reason::BAD_ARGUMENT)],
            )
            .send(
                "sim_set_motion tap (profile 5, a knock of peak 1.9 g along x): ACK",
                cmd(Command::SimSetMotion { profile: sim_motion::TAP, rate_dps: 1.9 }, 56),
                vec![ack(56, SIM_SET_MOTION)],
            )
            .send(
                "sim_set_motion tap of 16.5 g (a tap's argument is its peak in g, at most 16): NACK bad_argument",
                cmd(Command::SimSetMotion { profile: sim_motion::TAP, rate_dps: 16.5 }, 57),
                vec![nack(57, COMMAND, SIM_SET_MOTION, nack_reason::BAD_ARGUMENT)],
            )
            .done("CRC-valid requests the device cannot act on: one NACK each, naming the request and why"),
    );

    let mut v1_info = Vec::new();
    encode_version_into(&Message::Command(Command::GetInfo), 1, 60, &mut v1_info);
    c.insert(
        "versions".into(),
        Exchange::new()
            .send(
                "get_info framed in version 1: NACK bad_version, in a version-2 frame (the device's version), with \
                 the request's seq, type and opcode",
                v1_info,
                vec![nack(60, COMMAND, GET_INFO, nack_reason::BAD_VERSION)],
            )
            .send(
                "a version-1 frame of an unknown type, and a version-1 set_rate 5 Hz: NACK bad_version each (a \
                 frame not of the device's version is refused for that, whatever else is wrong with it)",
                [raw(1, 0x7f, 64, &[1]), {
                    let mut b = Vec::new();
                    encode_version_into(&Message::Command(Command::SetRate { rate_hz: 5 }), 1, 65, &mut b);
                    b
                }]
                .concat(),
                vec![
                    nack(64, 0x7f, 0, nack_reason::BAD_VERSION),
                    nack(65, COMMAND, SET_RATE, nack_reason::BAD_VERSION),
                ],
            )
            .send(
                "version 3, type unknown: NACK bad_version (the version is checked before the type)",
                raw(3, 0x7f, 61, &[1]),
                vec![nack(61, 0x7f, 0, nack_reason::BAD_VERSION)],
            )
            .send(
                "version 3 COMMAND: the opcode is its first payload byte, whatever version 3 means by it",
                raw(3, COMMAND, 62, &[START_STREAM, 1, 2]),
                vec![nack(62, COMMAND, START_STREAM, nack_reason::BAD_VERSION)],
            )
            .send(
                "nothing was acted on: not streaming",
                cmd(Command::GetStatus, 63),
                vec![answer("status", 63, COMMAND, GET_STATUS, json!({"flags": bits(0, streaming)}))],
            )
            .done("a device answers requests of its own version only (2), and NACKs the others bad_version"),
    );

    let mut corrupt = cmd(Command::StartStream, 71);
    corrupt[3] ^= 0x20;
    let mut too_short = Vec::new();
    cobs::encode(&[2, 0x10, 72, 1, 0, 0], &mut too_short);
    too_short.push(0);
    let mut oversize = vec![0x41u8; 1000];
    oversize.push(0);
    c.insert(
        "damage_gets_no_answer".into(),
        Exchange::new()
            .send(
                "fresh from boot: rx_errors 0",
                cmd(Command::GetStatus, 70),
                vec![answer("status", 70, COMMAND, GET_STATUS, json!({"rx_errors": 0}))],
            )
            .send("invalid COBS: no answer", vec![0x13, 0x37, 0xff, 0x00], vec![])
            .send("a start_stream with a bit flipped (CRC): no answer, not acted on", corrupt, vec![])
            .send("a 6-byte body (too short): no answer", too_short, vec![])
            .send("a lone 01 (an empty body): no answer", vec![0x01, 0x00], vec![])
            .send("a 1000-byte run (oversize): no answer", oversize, vec![])
            .send("idle delimiters: no answer, no error", vec![0, 0, 0], vec![])
            .send(
                "STATUS counts the five in rx_errors; not streaming",
                cmd(Command::GetStatus, 73),
                vec![answer("status", 73, COMMAND, GET_STATUS, json!({"rx_errors": 5, "flags": bits(0, streaming)}))],
            )
            .done("blocks damaged on the way (COBS, too short, CRC, oversize) are dropped silently and counted in rx_errors"),
    );

    c
}

/// Write (with UPDATE_VECTORS) and compare one folder of vectors.
fn check_folder(d: &Path, cases: &BTreeMap<String, Value>) {
    if std::env::var_os("UPDATE_VECTORS").is_some() {
        std::fs::create_dir_all(d).unwrap();
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "json") {
                std::fs::remove_file(p).unwrap();
            }
        }
        for (name, v) in cases {
            std::fs::write(d.join(format!("{name}.json")), serde_json::to_string_pretty(v).unwrap() + "\n").unwrap();
        }
    }
    let mut on_disk: Vec<String> = std::fs::read_dir(d)
        .unwrap_or_else(|e| panic!("{}: {e} (run with UPDATE_VECTORS=1)", d.display()))
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "json").then(|| p.file_stem()?.to_str().map(String::from))?
        })
        .collect();
    on_disk.sort();
    assert_eq!(on_disk, cases.keys().cloned().collect::<Vec<_>>(), "set of vector files in {}", d.display());
    for (name, v) in cases {
        let text = std::fs::read_to_string(d.join(format!("{name}.json"))).unwrap();
        let disk: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(&disk, v, "{name}.json differs from what the code produces (UPDATE_VECTORS=1 regenerates)");
    }
}

#[test]
fn vectors_on_disk_match_the_code() {
    check_folder(&dir(), &cases());
    check_folder(&dir().join("device"), &device_cases());
}

#[test]
fn vectors_cover_every_error_counter_and_message_type() {
    let cases = cases();
    let mut counters = BTreeMap::<String, u64>::new();
    let mut types = std::collections::BTreeSet::new();
    let mut versions = std::collections::BTreeSet::new();
    for v in cases.values() {
        for (k, n) in v["stats"].as_object().unwrap() {
            *counters.entry(k.clone()).or_default() += n.as_u64().unwrap();
        }
        for m in v["messages"].as_array().unwrap() {
            types.insert(m["type"].as_str().unwrap().to_string());
            versions.insert(m["version"].as_u64().unwrap());
        }
    }
    for (k, n) in &counters {
        assert!(*n > 0, "no vector exercises {k}");
    }
    assert_eq!(types.len(), 13, "{types:?}");
    assert_eq!(versions.into_iter().collect::<Vec<_>>(), vec![1, 2]);
}

#[test]
fn every_device_vector_request_is_what_its_note_says() {
    // The bytes of each step decode (or fail) as a device's decoder sees them: every expected
    // answer names a request frame of the step, by seq and type.
    for (name, v) in device_cases() {
        for step in v["steps"].as_array().unwrap() {
            let bytes: Vec<u8> = (0..step["send"].as_str().unwrap().len() / 2)
                .map(|i| u8::from_str_radix(&step["send"].as_str().unwrap()[2 * i..2 * i + 2], 16).unwrap())
                .collect();
            let blocks: Vec<&[u8]> = bytes.split(|&b| b == 0).filter(|b| !b.is_empty()).collect();
            for e in step["expect"].as_array().unwrap() {
                let (seq, ty) = (e["req_seq"].as_u64().unwrap() as u8, e["req_type"].as_u64().unwrap() as u8);
                let named = blocks.iter().any(|b| {
                    let mut body = Vec::new();
                    cobs::decode(b, &mut body).is_some() && body.len() >= 3 && body[1] == ty && body[2] == seq
                });
                assert!(named, "{name}: {} expects an answer to a request it does not send", step["note"]);
            }
        }
    }
}
