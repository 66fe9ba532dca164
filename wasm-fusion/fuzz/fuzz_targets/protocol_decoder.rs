//! The link's frame decoder (`protocol::Decoder`, used by the live worker and the log reader) on
//! arbitrary bytes in arbitrary chunks: never panics, chunking does not change what decodes, and
//! every decoded message encodes (in its frame's version) to a frame that decodes to the same
//! encoding again.
#![no_main]
use libfuzzer_sys::fuzz_target;
use wasm_fusion::protocol::encoder::encode_version;
use wasm_fusion::protocol::Decoder;

fuzz_target!(|data: &[u8]| {
    let Some((&k, bytes)) = data.split_first() else { return };
    let (whole, whole_stats) = Decoder::decode_all(bytes);
    let mut d = Decoder::new();
    let mut chunked = Vec::new();
    for c in bytes.chunks(usize::from(k) + 1) {
        d.push(c, &mut chunked);
    }
    assert_eq!(d.stats, whole_stats);
    assert_eq!(chunked.len(), whole.len());
    // Compared by their encodings: a NaN argument (a valid frame the device refuses) is not
    // equal to itself.
    for (a, b) in chunked.iter().zip(&whole) {
        assert_eq!(encode_version(&a.message, a.version, a.seq), encode_version(&b.message, b.version, b.seq));
    }
    for m in &whole {
        let frame = encode_version(&m.message, m.version, m.seq);
        assert_eq!(frame.last(), Some(&0), "a frame ends with its delimiter");
        assert!(!frame[..frame.len() - 1].contains(&0), "COBS leaves no 0x00 inside a frame");
        let (again, stats) = Decoder::decode_all(&frame);
        assert_eq!(stats.errors(), 0, "{:?}", m.message);
        assert_eq!(again.len(), 1);
        assert_eq!(encode_version(&again[0].message, again[0].version, again[0].seq), frame);
    }
});
