//! Version-1 SD logs stay readable (docs/protocol.md, "Version 1"): the bundled demo recording,
//! web/public/demo/DEMO0001.BIN, was written in version 1, as are the logs on users' cards. Read
//! as it is, it must give exactly what the same frames give re-encoded in version 2.

use wasm_fusion::log::sd_log::{read, LogFile};
use wasm_fusion::protocol::encoder::encode_version_into;
use wasm_fusion::protocol::Decoder;

const DEMO: &[u8] = include_bytes!("../../web/public/demo/DEMO0001.BIN");

fn same_samples(a: &LogFile, b: &LogFile) {
    assert_eq!(a.nodes.len(), b.nodes.len());
    for (x, y) in a.nodes.iter().zip(&b.nodes) {
        assert_eq!(x.node_id, y.node_id);
        assert_eq!(x.t_us, y.t_us);
        assert_eq!(x.acc_counts, y.acc_counts);
        assert_eq!(x.gyr_counts, y.gyr_counts);
        assert_eq!(x.mag_counts, y.mag_counts);
        assert_eq!(x.temp_cdeg, y.temp_cdeg);
        assert_eq!(x.onboard_wxyz, y.onboard_wxyz);
        assert_eq!(x.flags, y.flags);
        assert_eq!((x.seq_gaps, x.restarts), (y.seq_gaps, y.restarts));
    }
}

#[test]
fn the_demo_log_is_version_1_and_reads_whole() {
    let mut frames = Vec::new();
    let mut dec = Decoder::new();
    dec.push(DEMO, &mut frames);
    assert!(frames.len() > 10_000, "{} frames", frames.len());
    assert!(frames.iter().all(|d| d.version == 1), "the demo was written in version 1");
    assert_eq!(dec.stats.errors(), 0, "{:?}", dec.stats);

    let log = read(DEMO);
    assert_eq!(log.report.stats.errors(), 0);
    assert_eq!(log.report.bytes_skipped, 0);
    assert!(!log.report.truncated_tail);
    let info = log.device_info.expect("DEVICE_INFO in the header");
    assert_eq!(info.protocol_version, 1);
    assert!(info.acc_mg_per_lsb > 0.0 && info.gyr_mdps_per_lsb > 0.0 && info.mag_mgauss_per_lsb > 0.0);
    assert!(log.calibration.is_some_and(|c| c.crc_ok()), "the header's CALIBRATION, CRC right");
    assert!(log.log_start.is_some());
    assert!(log.sample_count() > 10_000, "{} samples", log.sample_count());

    // The same messages in version-2 frames: the reader must not care which version it read.
    let mut v2 = vec![0u8];
    for d in &frames {
        encode_version_into(&d.message, 2, d.seq, &mut v2);
    }
    let log2 = read(&v2);
    assert_eq!(log2.report.stats.errors(), 0);
    same_samples(&log, &log2);
    assert_eq!(log.device_info, log2.device_info);
    assert_eq!(log.calibration, log2.calibration);
    assert_eq!(log.log_start, log2.log_start);
    assert_eq!(log.status, log2.status);
}
