//! Messages → wire bytes (COBS frames each ended by 0x00).

use super::cobs;
use super::frame::{build_body, DELIMITER, PROTOCOL_VERSION};
use super::le::Writer;
use super::messages::Message;

/// Append one framed message to `out`, in this crate's protocol version.
pub fn encode_into(msg: &Message, seq: u8, out: &mut Vec<u8>) {
    encode_version_into(msg, PROTOCOL_VERSION, seq, out);
}

/// One framed message.
pub fn encode(msg: &Message, seq: u8) -> Vec<u8> {
    let mut out = Vec::new();
    encode_into(msg, seq, &mut out);
    out
}

/// Append one framed message in protocol version `version` (1 or 2): a host talking to a
/// version-1 module frames its requests in version 1 (their layouts did not change), and the
/// tests write version-1 logs.
pub fn encode_version_into(msg: &Message, version: u8, seq: u8, out: &mut Vec<u8>) {
    let mut w = Writer::default();
    msg.write_payload(version, &mut w);
    encode_raw_into(version, msg.msg_type(), seq, &w.buf, out);
}

/// One framed message in protocol version `version`.
pub fn encode_version(msg: &Message, version: u8, seq: u8) -> Vec<u8> {
    let mut out = Vec::new();
    encode_version_into(msg, version, seq, &mut out);
    out
}

/// Frame arbitrary header fields and payload (tests and vectors use it for invalid frames).
pub fn encode_raw_into(version: u8, msg_type: u8, seq: u8, payload: &[u8], out: &mut Vec<u8>) {
    cobs::encode(&build_body(version, msg_type, seq, payload), out);
    out.push(DELIMITER);
}
