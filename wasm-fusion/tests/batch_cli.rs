//! `npm run batch` end to end: the binary on a folder of real logs (the bundled demo
//! recordings), a subfolder, and corrupt files. Every good file's modules are in the table, every
//! bad file is in the report with its reason, and the batch is not stopped by them.

use std::path::{Path, PathBuf};
use std::process::Command;

const DEMO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../web/public/demo");

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("batch-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn copy(from: &str, to: &Path) {
    std::fs::copy(Path::new(DEMO).join(from), to).unwrap();
}

fn run(args: &[&Path], jobs: &str) -> (i32, String) {
    let mut c = Command::new(env!("CARGO_BIN_EXE_batch"));
    c.arg(args[0]).arg("--out").arg(args[1]).args(["--jobs", jobs]);
    let out = c.output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into())
}

fn rows(path: &Path) -> Vec<Vec<String>> {
    // The fields the test reads hold no quoted commas before the last column.
    std::fs::read_to_string(path).unwrap().lines().skip(1).map(|l| l.split(',').map(str::to_string).collect()).collect()
}

#[test]
fn a_folder_of_good_and_corrupt_files() {
    let dir = temp_dir("study");
    std::fs::create_dir_all(dir.join("p02")).unwrap();
    copy("limbs/walk/foot.BIN", &dir.join("p01_foot.BIN"));
    copy("limbs/lower/1_thigh.BIN", &dir.join("p02/thigh.BIN"));
    copy("DEMO0001.BIN", &dir.join("p02/arm.BIN"));
    let demo = std::fs::read(Path::new(DEMO).join("DEMO0001.BIN")).unwrap();
    std::fs::write(dir.join("p03_header_only.BIN"), &demo[..40]).unwrap(); // no sample frame
    std::fs::write(dir.join("p04_noise.BIN"), (0..4096u32).map(|i| (i * 7919 % 251) as u8).collect::<Vec<_>>())
        .unwrap();
    std::fs::write(dir.join("p05_notes.csv"), "subject,height\np05,1.80\n").unwrap();
    std::fs::write(dir.join("README.txt"), "not a recording: ignored").unwrap();
    let out = dir.join("out");

    let (code, stderr) = run(&[&dir, &out], "2");
    assert_eq!(code, 1, "some files failed: exit 1\n{stderr}");
    assert!(stderr.contains("6/6 files"), "progress line:\n{stderr}");

    let report = rows(&out.join("report.csv"));
    let status = |f: &str| report.iter().find(|r| r[0] == f).map(|r| (r[1].clone(), r[3..].join(",")));
    assert_eq!(report.len(), 6, "{report:?}");
    for ok in ["p01_foot.BIN", "p02/arm.BIN", "p02/thigh.BIN"] {
        assert_eq!(status(ok).unwrap().0, "ok", "{ok}");
    }
    let (s, why) = status("p03_header_only.BIN").unwrap();
    assert!(s == "failed" && why.contains("no samples could be read"), "{why}");
    let (s, why) = status("p04_noise.BIN").unwrap();
    assert!(s == "failed" && why.contains("neither a module log nor a CSV"), "{why}");
    let (s, why) = status("p05_notes.csv").unwrap();
    // Not a recording of any layout the importers know, nor a mappable CSV (log/import).
    assert!(s == "failed" && why.contains("cannot be mapped"), "{why}");

    let table = rows(&out.join("table.csv"));
    assert_eq!(table.len(), 3, "one row per module of the good files: {table:?}");
    // The walk: the gait CLI's strides (20, at ≈ 112 steps/min).
    let foot = table.iter().find(|r| r[0] == "p01_foot.BIN").unwrap();
    assert_eq!(foot[13], "20", "{foot:?}");
    let cadence: f64 = foot[14].parse().unwrap();
    assert!((cadence - 111.7).abs() < 0.1, "{cadence}");
    // The arm recording: no strides, and the reason.
    let arm = table.iter().find(|r| r[0] == "p02/arm.BIN").unwrap();
    assert_eq!(arm[13], "0");
    assert!(!arm[19].is_empty(), "the reason no stride was found: {arm:?}");

    // The same table whatever the number of threads.
    let out1 = dir.join("out1");
    let (code1, _) = run(&[&dir, &out1], "1");
    assert_eq!(code1, 1);
    assert_eq!(std::fs::read(out.join("table.csv")).unwrap(), std::fs::read(out1.join("table.csv")).unwrap());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn usage_errors_and_an_empty_folder() {
    let dir = temp_dir("empty");
    let (code, stderr) = run(&[&dir, &dir.join("out")], "2");
    assert_eq!(code, 1);
    assert!(stderr.contains("no recordings"), "{stderr}");
    let out = Command::new(env!("CARGO_BIN_EXE_batch")).arg(&dir).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "no --out: usage");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sensor_logger_export_folder_is_one_recording() {
    let dir = temp_dir("sensor-logger");
    let vectors = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/vectors/import");
    std::fs::create_dir_all(dir.join("p01_walk")).unwrap();
    std::fs::create_dir_all(dir.join("p02_walk")).unwrap();
    for name in ["TotalAcceleration", "Gyroscope", "Magnetometer"] {
        let from = vectors.join(format!("sensor-logger-{name}.csv"));
        std::fs::copy(&from, dir.join("p01_walk").join(format!("{name}.csv"))).unwrap();
    }
    // The second export lacks its gyroscope: that recording fails with the file it needs.
    std::fs::copy(vectors.join("sensor-logger-TotalAcceleration.csv"), dir.join("p02_walk/TotalAcceleration.csv"))
        .unwrap();
    copy("limbs/walk/foot.BIN", &dir.join("p02_walk/foot.BIN"));
    let out = dir.join("out");
    let (code, stderr) = run(&[&dir, &out], "2");
    assert_eq!(code, 1, "{stderr}");
    let report = rows(&out.join("report.csv"));
    let status: Vec<(&str, &str)> = report.iter().map(|r| (r[0].as_str(), r[1].as_str())).collect();
    assert_eq!(status, [("p01_walk", "ok"), ("p02_walk", "failed"), ("p02_walk/foot.BIN", "ok")]);
    let why = report[1][3..].join(",");
    assert!(why.contains("open Gyroscope.csv of the same export"), "{why}");
    let table = rows(&out.join("table.csv"));
    let export: Vec<&Vec<String>> = table.iter().filter(|r| r[0] == "p01_walk").collect();
    assert_eq!(export.len(), 1, "one module for the export's three files");
    assert_eq!((export[0][2].as_str(), export[0][7].as_str()), ("200", "yes"), "200 samples, with magnetometer");
    let _ = std::fs::remove_dir_all(&dir);
}
