//! Accuracy regression of the robust filters on three real BROAD trials (../../shared/broad):
//! undisturbed, a magnet on the table, a magnet attached to the sensor. The limits are the
//! figures in docs/fusion.md plus 0.05°; a change that makes a filter worse fails here.

use std::io::Read;
use std::path::Path;

use wasm_fusion::filters::registry::run_batch;
use wasm_fusion::log::broad_csv;
use wasm_fusion::orientation::EarthFrame;
use wasm_fusion::testkit::broad_metric::broad_errors;

const MARGIN_DEG: f64 = 0.05;

/// (trial, documented total RMSE of `robust`, of `robust_offline`), degrees.
const DOCUMENTED: [(&str, f64, f64); 3] = [
    ("01_undisturbed_slow_rotation_A", 1.72, 1.48),
    ("28_disturbed_stationary_magnet_A", 1.94, 1.60),
    ("32_disturbed_attached_magnet_1cm", 1.15, 1.15),
];

fn total_rmse_deg(filter: &str, trial: &str) -> f64 {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/broad").join(format!("{trial}.csv.gz"));
    let bytes =
        std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e} (the BROAD trials are needed)", path.display()));
    let mut text = String::new();
    flate2::read::MultiGzDecoder::new(&bytes[..]).read_to_string(&mut text).expect("gunzip");
    let rec = broad_csv::parse(&text).expect("parse");
    let out = run_batch(filter, "", &rec.series(), EarthFrame::Enu).expect("run");
    assert!(out.quat_wxyz.iter().all(|v| v.is_finite()), "{filter} on {trial}: non-finite output");
    broad_errors(&out.quat_wxyz, &rec.truth_wxyz, &rec.movement).total_deg
}

#[test]
fn online_robust_filter_keeps_its_accuracy() {
    for (trial, online_deg, _) in DOCUMENTED {
        let got = total_rmse_deg("robust", trial);
        assert!(got <= online_deg + MARGIN_DEG, "robust on {trial}: {got:.3}° > documented {online_deg}°");
    }
}

#[test]
fn offline_robust_filter_keeps_its_accuracy() {
    for (trial, _, offline_deg) in DOCUMENTED {
        let got = total_rmse_deg("robust_offline", trial);
        assert!(got <= offline_deg + MARGIN_DEG, "robust_offline on {trial}: {got:.3}° > documented {offline_deg}°");
    }
}
