//! The frame layer: `version | type | seq | payload | CRC-32 (LE)`, COBS-encoded, ended by 0x00.

use super::crc::crc32;

/// Protocol version carried in byte 0 of every frame this crate sends.
pub const PROTOCOL_VERSION: u8 = 2;
/// The oldest version it reads (SD logs and modules of version 1; docs/protocol.md, "Version 1").
pub const OLDEST_VERSION: u8 = 1;
/// Additions to version 2 this crate knows (DEVICE_INFO `protocol_revision`).
pub const PROTOCOL_REVISION: u8 = 0;

/// Versions whose payloads this crate can read.
pub fn version_known(version: u8) -> bool {
    (OLDEST_VERSION..=PROTOCOL_VERSION).contains(&version)
}
/// Bytes before the payload: version, type, seq.
pub const HEADER_LEN: usize = 3;
pub const CRC_LEN: usize = 4;
/// Longest payload (version 1: 200); a frame body (header + payload + CRC) is at most 247 bytes,
/// a COBS block at most 248.
pub const MAX_PAYLOAD_LEN: usize = 240;
pub const MAX_BODY_LEN: usize = HEADER_LEN + MAX_PAYLOAD_LEN + CRC_LEN;
/// Longest COBS block between delimiters; longer runs are dropped as oversize.
pub const MAX_ENCODED_LEN: usize = super::cobs::max_encoded_len(MAX_BODY_LEN);
pub const DELIMITER: u8 = 0x00;

/// A frame body after COBS decoding and the CRC check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameBody<'a> {
    pub version: u8,
    pub msg_type: u8,
    pub seq: u8,
    pub payload: &'a [u8],
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// Shorter than header + CRC.
    TooShort,
    BadCrc,
}

/// Build the unencoded body of a frame.
pub fn build_body(version: u8, msg_type: u8, seq: u8, payload: &[u8]) -> Vec<u8> {
    let mut b = Vec::with_capacity(HEADER_LEN + payload.len() + CRC_LEN);
    b.extend_from_slice(&[version, msg_type, seq]);
    b.extend_from_slice(payload);
    let crc = crc32(&b);
    b.extend_from_slice(&crc.to_le_bytes());
    b
}

/// Split and check a decoded body.
pub fn parse_body(body: &[u8]) -> Result<FrameBody<'_>, FrameError> {
    if body.len() < HEADER_LEN + CRC_LEN {
        return Err(FrameError::TooShort);
    }
    let (data, crc) = body.split_at(body.len() - CRC_LEN);
    if crc32(data).to_le_bytes() != crc {
        return Err(FrameError::BadCrc);
    }
    Ok(FrameBody { version: data[0], msg_type: data[1], seq: data[2], payload: &data[HEADER_LEN..] })
}
