//! The file reader of the Recordings view (`log::RecordingReader`: sniffing, SD logs, CSV) on
//! arbitrary bytes fed in arbitrary chunks. Besides "never panics": reading in chunks gives the
//! same recording as reading the whole file at once, and the report accounts for every byte.
#![no_main]
use libfuzzer_sys::fuzz_target;
use wasm_fusion::log::recording::{open, RecordingFormat, RecordingReader};

fuzz_target!(|data: &[u8]| {
    // The first byte chooses the chunk size (1…256), the rest is the file.
    let Some((&k, file)) = data.split_first() else { return };
    let chunk = usize::from(k) + 1;
    let mut reader = RecordingReader::new();
    for c in file.chunks(chunk) {
        reader.push(c);
    }
    let chunked = reader.finish();
    let whole = open(file);
    match (&chunked, &whole) {
        (Ok(a), Ok(b)) => {
            assert_eq!(a.modules.len(), b.modules.len());
            for (x, y) in a.modules.iter().zip(&b.modules) {
                assert_eq!(x.samples.t_s.len(), y.samples.t_s.len());
                assert!(x.samples.t_s.iter().zip(&y.samples.t_s).all(|(p, q)| p.to_bits() == q.to_bits()));
                assert_eq!(x.missing_samples, y.missing_samples);
                assert_eq!(x.restarts, y.restarts);
                // In a log, time goes forwards within a module (a restart continues after a gap);
                // a CSV's time column is the file's own (the filters flag steps that are not > 0).
                if a.format == RecordingFormat::Log {
                    assert!(x.samples.t_s.windows(2).all(|w| w[1] >= w[0]), "time went backwards");
                }
            }
            if let (Some(ra), Some(rb)) = (&a.report, &b.report) {
                assert_eq!(ra.bytes_total, file.len());
                assert_eq!(ra.bytes_skipped, rb.bytes_skipped);
                assert_eq!(ra.skipped, rb.skipped);
                assert!(ra.bytes_skipped <= ra.bytes_total);
                assert_eq!(ra.truncated_tail, rb.truncated_tail);
            }
        }
        (Err(a), Err(b)) => assert_eq!(a, b),
        _ => panic!("chunked and whole reads disagree: {:?} vs {:?}", chunked.as_ref().err(), whole.as_ref().err()),
    }
});
