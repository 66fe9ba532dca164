//! The log reader past the CRC: the input is a script of well-formed log frames (type chosen
//! from the ones a log holds, payload bytes from the input, a valid CRC), so the fuzzer reaches
//! what comes after decoding — device times (restarts, huge or equal values), scale factors and
//! calibrations with any values (NaN, ∞, 0), node ids, frame counters — which random bytes almost
//! never get through the CRC to. Checks as `recording_reader`: no panic, chunked = whole, time
//! forwards per module.
#![no_main]
use libfuzzer_sys::fuzz_target;
use wasm_fusion::log::recording::{open, RecordingReader};
use wasm_fusion::protocol::encoder::encode_raw_into;
use wasm_fusion::protocol::messages::{block_len, CALIBRATION_LEN, REPLY_LEN};

/// (version, type, payload length) of the frames a log holds: SAMPLE, STATUS, DEVICE_INFO,
/// LOG_START, CALIBRATION, in version 2 and in version 1 (old cards). A CALIBRATION is longer
/// when its block's format (its first field) carries more (format 2: the gyroscope matrix).
const FRAMES: [(u8, u8, usize); 10] = [
    (2, 0x01, 47),
    (2, 0x02, 29),
    (2, 0x03, 39),
    (2, 0x04, 12),
    (2, 0x22, 147),
    (1, 0x01, 47),
    (1, 0x02, 26),
    (1, 0x03, 35),
    (1, 0x04, 12),
    (1, 0x22, 144),
];

fuzz_target!(|data: &[u8]| {
    let Some((&k, mut script)) = data.split_first() else { return };
    let mut file = vec![0u8];
    // Each step: selector byte (frame type, and whether to repeat the previous payload with a new
    // seq — long runs of samples), seq byte, then the payload bytes (zero-padded at the end).
    let mut last_payload = Vec::new();
    while script.len() >= 2 && file.len() < 1 << 16 {
        let (sel, seq) = (script[0], script[1]);
        script = &script[2..];
        let (version, ty, len) = FRAMES[usize::from(sel & 0x7f) % FRAMES.len()];
        let mut take = |n: usize| {
            let k = n.min(script.len());
            let mut p = script[..k].to_vec();
            script = &script[k..];
            p.resize(n, 0);
            p
        };
        let mut payload: Vec<u8> =
            if sel & 0x80 != 0 && last_payload.len() == len { last_payload.clone() } else { take(len) };
        if ty == 0x22 {
            let at = if version >= 2 { REPLY_LEN } else { 0 };
            let format = u16::from_le_bytes([payload[at], payload[at + 1]]);
            payload.extend(take(block_len(format) - CALIBRATION_LEN));
        }
        encode_raw_into(version, ty, seq, &payload, &mut file);
        last_payload = payload;
    }
    let mut reader = RecordingReader::new();
    for c in file.chunks(usize::from(k) * 7 + 1) {
        reader.push(c);
    }
    let chunked = reader.finish();
    let whole = open(&file);
    match (&chunked, &whole) {
        (Ok(a), Ok(b)) => {
            assert_eq!(a.modules.len(), b.modules.len());
            for (x, y) in a.modules.iter().zip(&b.modules) {
                assert_eq!(x.samples.t_s.len(), y.samples.t_s.len());
                assert_eq!(x.restarts, y.restarts);
                assert!(x.samples.t_s.windows(2).all(|w| w[1] >= w[0]), "time went backwards");
            }
            let r = a.report.as_ref().expect("a log has a report");
            assert_eq!(r.bytes_skipped, 0, "well-formed frames are never skipped");
        }
        (Err(a), Err(b)) => assert_eq!(a, b),
        _ => panic!("chunked and whole reads disagree"),
    }
});
