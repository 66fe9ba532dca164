//! `npm run limb` end to end: the binary on CSV files of a simulated limb (with and without
//! magnetometer columns), its BVH, and its errors on bad input.

use std::path::PathBuf;
use std::process::Command;

use wasm_fusion::body::segment_chain::{Limb, Side};
use wasm_fusion::testkit::limb_simulation::{simulate_limb, FieldModel, LimbSimSettings, SimulatedLimb};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("limb-cli-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(args: &[String]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_limb")).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// The three modules' CSV files; `six_axis` leaves the magnetometer columns out.
fn write_files(sim: &SimulatedLimb, dir: &std::path::Path, six_axis: bool) -> Vec<String> {
    (0..3)
        .map(|k| {
            let mut text = sim.module_csv(k);
            if six_axis {
                text = text.lines().map(|l| l.split(',').take(7).collect::<Vec<_>>().join(",") + "\n").collect();
            }
            let path = dir.join(format!("{}_{}.csv", k + 1, sim.chain.limb.segment_names()[k]));
            std::fs::write(&path, text).unwrap();
            path.display().to_string()
        })
        .collect()
}

fn args(limb: &str, side: &str, extra: &[&str], files: &[String]) -> Vec<String> {
    let mut a: Vec<String> =
        ["--limb", limb, "--side", side, "--reference-pose", "0.5-2.8"].iter().map(|s| s.to_string()).collect();
    a.extend(extra.iter().map(|s| s.to_string()));
    a.extend(files.iter().cloned());
    a
}

/// RMS error per angle over the free movement.
fn rms_vs_truth(sim: &SimulatedLimb, json: &serde_json::Value) -> [f64; 9] {
    let t: Vec<f64> = json["t_s"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let angles = json["angles_deg"].as_array().unwrap();
    assert_eq!(t.len(), angles.len());
    let (m0, m1) = sim.protocol.movement_s;
    let (mut sum, mut n) = ([0.0; 9], 0);
    for (i, &ti) in t.iter().enumerate() {
        if ti < m0 + 2.0 || ti > m1 {
            continue;
        }
        let j = sim.t_s.partition_point(|&x| x < ti - 1e-6);
        for a in 0..9 {
            let mut d = angles[i][a].as_f64().unwrap() - sim.angles_deg[j][a];
            d -= 360.0 * (d / 360.0).round();
            sum[a] += d * d;
        }
        n += 1;
    }
    sum.map(|s| (s / n as f64).sqrt())
}

/// A leg in a room whose field turns (9D) and the same leg without magnetometer (6D): the knee
/// flexion within 3° RMS either way, its flexion positive, the heading source of each joint
/// named; the BVH written.
#[test]
fn limb_cli_lower_limb_with_and_without_magnetometer() {
    let settings = LimbSimSettings {
        movement_s: 60.0,
        soft_tissue_deg: 2.0,
        travel_m: 1.0,
        field: FieldModel::Indoor { turn_deg: 30.0, seed: 5 },
        ..LimbSimSettings::new(Limb::Lower, Side::Right, 100.0, 77)
    };
    let sim = simulate_limb(&settings);
    for six_axis in [false, true] {
        let dir = temp_dir(if six_axis { "6d" } else { "9d" });
        let files = write_files(&sim, &dir, six_axis);
        let bvh = dir.join("leg.bvh").display().to_string();
        // The protocol's flexion windows (typed: on this indoor session the windows are not
        // found automatically, see docs/body.md).
        let (code, stdout, stderr) =
            run(&args("lower", "right", &["--flexions", "3-6,6-9,9-12", "--bvh", &bvh], &files));
        assert_eq!(code, 0, "{stderr}");
        let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        let names: Vec<&str> = json["names"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
        assert_eq!(names[3], "knee_flexion");
        let rms = rms_vs_truth(&sim, &json);
        println!("{}: RMS {rms:.2?}; warnings {}", if six_axis { "6D" } else { "9D" }, json["warnings"]);
        assert!(rms[3] < 3.0, "knee flexion RMS {:.2}°", rms[3]);
        assert!(rms[6] < 3.0, "ankle dorsiflexion RMS {:.2}°", rms[6]);
        let joints = json["joints"].as_array().unwrap();
        assert_eq!(joints[1]["heading_source"], "2-DoF constraint");
        // The ankle from its constraint: 2-DoF where its hinge explains < 80 % (limb_heading.rs).
        let ankle = joints[2]["heading_source"].as_str().unwrap();
        assert!(ankle == "2-DoF constraint" || ankle == "hinge constraint", "ankle {ankle}");
        assert_eq!(joints[1]["direction_from_flexion"], true);
        let hip = joints[0]["heading_source"].as_str().unwrap();
        if six_axis {
            assert_eq!(hip, "gyroscope");
            let w = json["warnings"].to_string();
            assert!(w.contains("hip: no magnetometer"), "{w}");
        } else {
            assert!(hip.starts_with("magnetometer"), "{hip}");
        }
        let modules = json["modules"].as_array().unwrap();
        assert_eq!(modules[0]["magnetometer"], !six_axis);
        let text = std::fs::read_to_string(&bvh).unwrap();
        assert!(text.starts_with("HIERARCHY") && text.contains("MOTION"), "BVH");
    }
}

#[test]
fn limb_cli_bad_input_names_the_file_and_row() {
    let sim =
        simulate_limb(&LimbSimSettings { movement_s: 6.0, ..LimbSimSettings::new(Limb::Upper, Side::Left, 100.0, 3) });
    let dir = temp_dir("bad");
    let files = write_files(&sim, &dir, false);
    // A NaN in the forearm's 5th data row.
    let text = std::fs::read_to_string(&files[1]).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut fields: Vec<String> = lines[5].split(',').map(String::from).collect();
    fields[4] = "NaN".into();
    lines[5] = fields.join(",");
    let broken = dir.join("broken.csv");
    std::fs::write(&broken, lines.join("\n")).unwrap();
    let with_broken = vec![files[0].clone(), broken.display().to_string(), files[2].clone()];
    let (code, stdout, stderr) = run(&args("upper", "left", &[], &with_broken));
    assert_eq!(code, 1);
    assert!(stdout.is_empty());
    assert!(stderr.contains("broken.csv") && stderr.contains("data rows 5"), "{stderr}");
    // A missing column.
    let no_gyr = dir.join("no_gyr.csv");
    std::fs::write(&no_gyr, text.replace("gyr_z", "gyro_z")).unwrap();
    let (code, _, stderr) =
        run(&args("upper", "left", &[], &[files[0].clone(), files[1].clone(), no_gyr.display().to_string()]));
    assert_eq!(code, 1);
    assert!(stderr.contains("no_gyr.csv") && stderr.contains("gyr_z"), "{stderr}");
    // Time going backwards.
    let mut back = lines.clone();
    back[5] = text.lines().nth(2).unwrap().to_string();
    let backwards = dir.join("backwards.csv");
    std::fs::write(&backwards, back.join("\n")).unwrap();
    let (code, _, stderr) =
        run(&args("upper", "left", &[], &[backwards.display().to_string(), files[1].clone(), files[2].clone()]));
    assert_eq!(code, 1);
    assert!(stderr.contains("backwards.csv") && stderr.contains("data row 5"), "{stderr}");
    // A missing file, and usage errors.
    let (code, _, stderr) = run(&args("upper", "left", &[], &[files[0].clone(), files[1].clone(), "nope.csv".into()]));
    assert_eq!(code, 1);
    assert!(stderr.contains("nope.csv"), "{stderr}");
    let (code, _, stderr) = run(&args("upper", "left", &[], &files[..2]));
    assert_eq!(code, 2);
    assert!(stderr.contains("three recordings"), "{stderr}");
}
