//! `npm run gait` end to end: the binary on CSV files written from the synthetic walking model,
//! and its errors on bad input.

use std::path::PathBuf;
use std::process::Command;

use wasm_fusion::body::gait_events::Segment;
use wasm_fusion::testkit::walking_simulation::{simulate_walk, WalkSimSettings, WalkingSpeed};

fn temp_file(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gait-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn run(args: &[&std::path::Path]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gait")).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

fn median_abs_ms(mut v: Vec<f64>) -> f64 {
    v.iter_mut().for_each(|x| *x = x.abs() * 1000.0);
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn gait_cli_finds_the_strides_of_a_generated_walk() {
    let sim = simulate_walk(&WalkSimSettings::new(100.0, WalkingSpeed::Normal, 42));
    let path = temp_file("walk.csv", &sim.to_csv());
    let (code, stdout, stderr) = run(&[&path]);
    assert_eq!(code, 0, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let strides = json["strides"].as_array().unwrap();
    assert_eq!(strides.len(), sim.strides.len(), "no missed or spurious stride");
    let hs: Vec<f64> =
        strides.iter().zip(&sim.strides).map(|(s, t)| s["heel_strike_s"].as_f64().unwrap() - t.heel_strike_s).collect();
    let to: Vec<f64> =
        strides.iter().zip(&sim.strides).map(|(s, t)| s["toe_off_s"].as_f64().unwrap() - t.toe_off_s).collect();
    assert!(median_abs_ms(hs.clone()) <= 20.0 && median_abs_ms(to.clone()) <= 20.0, "HS {hs:?} TO {to:?}");
    for key in [
        "stride_time_s",
        "cadence_steps_min",
        "stance_pct",
        "swing_pct",
        "pitch_heel_strike_deg",
        "pitch_toe_off_deg",
        "foot_flat_s",
        "heel_off_s",
    ] {
        assert!(strides[0][key].is_number(), "{key} missing");
    }
    let cadence = json["cadence_steps_min"]["mean"].as_f64().unwrap();
    assert!((cadence - 120.0 / 1.08).abs() < 5.0, "cadence {cadence}");
    assert!(json["activity"]["active_time_s"].as_f64().unwrap() > 15.0);
}

#[test]
fn gait_cli_shank() {
    let sim = simulate_walk(&WalkSimSettings {
        segment: Segment::Shank,
        ..WalkSimSettings::new(100.0, WalkingSpeed::Fast, 43)
    });
    let path = temp_file("shank.csv", &sim.to_csv());
    let (code, stdout, stderr) = run(&[std::path::Path::new("--shank"), &path]);
    assert_eq!(code, 0, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(json["segment"], "shank");
    let strides = json["strides"].as_array().unwrap();
    assert_eq!(strides.len(), sim.strides.len(), "no missed or spurious stride");
    let hs: Vec<f64> =
        strides.iter().zip(&sim.strides).map(|(s, t)| s["heel_strike_s"].as_f64().unwrap() - t.heel_strike_s).collect();
    let to: Vec<f64> =
        strides.iter().zip(&sim.strides).map(|(s, t)| s["toe_off_s"].as_f64().unwrap() - t.toe_off_s).collect();
    assert!(median_abs_ms(hs.clone()) <= 20.0 && median_abs_ms(to.clone()) <= 20.0, "HS {hs:?} TO {to:?}");
    assert!(strides[0]["foot_flat_s"].is_null() && strides[0]["heel_off_s"].is_null(), "not observable from a shank");
    // Without --shank the same file is read as a foot, and says so, with a warning that the
    // module never stood still (a shank is never assumed).
    let (_, stdout, stderr) = run(&[&path]);
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(json["segment"], "foot");
    assert_eq!(json["placement_source"], "found");
    assert!(
        json["warnings"].as_array().unwrap().iter().any(|w| w.as_str().unwrap().contains("--placement shank")),
        "{json}"
    );
    assert!(stderr.contains("--placement shank"), "{stderr}");
    // --placement shank is --shank.
    let (code, stdout, _) = run(&[std::path::Path::new("--placement"), std::path::Path::new("shank"), &path]);
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!((code, json["segment"].as_str(), json["placement_source"].as_str()), (0, Some("shank"), Some("given")));
}

#[test]
fn gait_cli_two_feet() {
    // The right foot: the same walk half a stride later (a perfectly symmetric gait).
    let left = simulate_walk(&WalkSimSettings::new(100.0, WalkingSpeed::Normal, 5));
    let half_stride_s = 0.5 * left.strides[0].stride_time();
    let shifted: String = left
        .to_csv()
        .lines()
        .enumerate()
        .map(|(i, line)| match (i, line.split_once(',')) {
            (0, _) | (_, None) => format!("{line}\n"),
            (_, Some((t, rest))) => format!("{:.6},{rest}\n", t.parse::<f64>().unwrap() + half_stride_s),
        })
        .collect();
    let (l, r) = (temp_file("left.csv", &left.to_csv()), temp_file("right.csv", &shifted));
    let out = Command::new(env!("CARGO_BIN_EXE_gait")).arg("--left").arg(&l).arg("--right").arg(&r).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["left"]["strides"].as_array().unwrap().len(), 20);
    assert_eq!(json["right"]["strides"].as_array().unwrap().len(), 20);
    let b = &json["bilateral"];
    let steps = b["steps"].as_array().unwrap();
    assert!(steps.len() >= 40, "{} steps", steps.len());
    assert!(steps.windows(2).all(|w| w[0]["foot"] != w[1]["foot"]), "the feet alternate");
    assert!(b["step_time_asymmetry_pct"].as_f64().unwrap() < 10.0, "{b}");
    // Stance ≈ 61 %: both feet are on the ground for about 2 × 11 % of each stride.
    let ds = b["double_support_pct"]["left"].as_f64().unwrap();
    assert!(ds > 12.0 && ds < 32.0, "double support {ds} %");
}

#[test]
fn gait_cli_explains_bad_input() {
    let header = "t_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n";
    let rows =
        |n: usize, rate: f64| (0..n).map(|i| format!("{},0,0,9.81,0,0,0\n", i as f64 / rate)).collect::<String>();
    let cases = [
        ("missing.csv", format!("t_s,acc_x,acc_y,acc_z,gyr_x,gyr_z\n{}", "0,0,0,9.81,0,0\n"), "gyr_y"),
        (
            "nan.csv",
            format!("{header}{}0.9,NaN,0,9.81,0,0,0\n1.0,0,0,9.81,0,,0\n", rows(90, 100.0)),
            "2 of 92 data rows have NaN or empty time, accelerometer or gyroscope values (data rows 91, 92",
        ),
        ("short.csv", format!("{header}{}", rows(100, 100.0)), "too short"),
        ("slow.csv", format!("{header}{}", rows(400, 20.0)), "below 50 Hz"),
        ("still.csv", format!("{header}{}", rows(1000, 100.0)), "no walking"),
        ("text.csv", format!("{header}0,a,0,0,0,0,0\n"), "not a number"),
    ];
    for (name, text, expected) in cases {
        let (code, _, stderr) = run(&[&temp_file(name, &text)]);
        assert_eq!(code, 1, "{name}: {stderr}");
        assert!(stderr.contains(expected), "{name}: '{stderr}' should contain '{expected}'");
    }
    let (code, _, stderr) = run(&[]);
    assert_eq!(code, 2);
    assert!(stderr.contains("usage"));
    let (code, _, stderr) = run(&[std::path::Path::new("--toe-walking")]);
    assert_eq!(code, 2);
    assert!(stderr.contains("usage"));
}

/// The walk's CSV without the data rows `drop` says to leave out (0 = the first data row).
fn without_rows(csv: &str, drop: impl Fn(usize) -> bool) -> String {
    let mut lines = csv.lines();
    let mut out = format!("{}\n", lines.next().unwrap());
    for (i, l) in lines.enumerate() {
        if !drop(i) {
            out.push_str(l);
            out.push('\n');
        }
    }
    out
}

#[test]
fn gait_cli_uses_the_true_time_steps_of_dropped_packets() {
    // A wireless module's dropped packets: 1–3 samples missing every 0.4–0.5 s, and one gap of
    // 0.6 s (too long to bridge) in the middle of the walk.
    let sim = simulate_walk(&WalkSimSettings::new(100.0, WalkingSpeed::Normal, 61));
    let long_gap = 1200..1260;
    let csv = without_rows(&sim.to_csv(), |i| i % 47 < 1 + i / 47 % 3 || long_gap.contains(&i));
    let (code, stdout, stderr) = run(&[&temp_file("gaps.csv", &csv)]);
    assert_eq!(code, 0, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let gaps = &json["time_gaps"];
    assert!(gaps["count"].as_f64().unwrap() > 40.0, "{gaps}");
    assert_eq!(gaps["unbridged"], 1.0, "{gaps}");
    let longest = gaps["longest_s"].as_f64().unwrap();
    assert!((longest - 0.61).abs() < 0.015, "{gaps}");
    let dropped = gaps["strides_dropped"].as_f64().unwrap() as usize;
    assert!((1..=2).contains(&dropped), "the strides across the long gap: {gaps}");
    // Every true stride clear of the long gap is found (and none across it is reported), its
    // events where they were.
    let strides = json["strides"].as_array().unwrap();
    let (gap_from_s, gap_to_s) = (sim.t_s[long_gap.start - 1], sim.t_s[long_gap.end]);
    let clear: Vec<_> = sim
        .strides
        .iter()
        .filter(|x| x.next_heel_strike_s + 0.1 < gap_from_s || x.heel_strike_s - 0.1 > gap_to_s)
        .collect();
    assert!(clear.len() >= sim.strides.len() - 2);
    for x in &clear {
        assert!(
            strides.iter().any(|s| (s["heel_strike_s"].as_f64().unwrap() - x.heel_strike_s).abs() < 0.05),
            "stride at {} s not found",
            x.heel_strike_s
        );
    }
    assert_eq!(strides.len(), clear.len(), "{gaps}");
    let hs: Vec<f64> = strides
        .iter()
        .map(|s| {
            let t = s["heel_strike_s"].as_f64().unwrap();
            sim.strides.iter().map(|x| t - x.heel_strike_s).min_by(|a, b| a.abs().total_cmp(&b.abs())).unwrap()
        })
        .collect();
    assert!(median_abs_ms(hs.clone()) <= 20.0, "HS {hs:?}");
}

#[test]
fn gait_cli_takes_repeated_time_stamps() {
    // A wireless module that sent packets twice (IPOL 2023's Xsens files have such rows): the
    // repeats are left out, counted in the report, and the walk is analysed as without them.
    let sim = simulate_walk(&WalkSimSettings::new(100.0, WalkingSpeed::Normal, 63));
    let csv = sim.to_csv();
    let mut lines: Vec<String> = csv.lines().map(str::to_owned).collect();
    for row in [1500, 900, 300] {
        let t = lines[row].split_once(',').unwrap().0.to_owned();
        lines.insert(row + 1, format!("{t},0.3,0.1,9.7,0.01,0.02,0.03"));
    }
    let (code, stdout, stderr) = run(&[&temp_file("repeats.csv", &(lines.join("\n") + "\n"))]);
    assert_eq!(code, 0, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(json["time_gaps"]["repeated_time_stamps"], 3.0, "{}", json["time_gaps"]);
    assert_eq!(json["strides"].as_array().unwrap().len(), sim.strides.len());
}

#[test]
fn gait_cli_never_silently_empty() {
    // One step, then standing: a swing is found, a stride (two heel strikes) not: the report
    // has "strides": [] and a reason, stderr says it, and the exit code is 1.
    let sim = simulate_walk(&WalkSimSettings::new(100.0, WalkingSpeed::Normal, 62));
    let end = sim.strides[0].heel_strike_s + 0.3;
    let keep = sim.t_s.iter().position(|&t| t >= end).unwrap();
    let csv = without_rows(&sim.to_csv(), |i| i >= keep);
    let still: String = (0..600)
        .map(|k| {
            let t = sim.t_s[keep - 1] + (k + 1) as f64 * 0.01;
            format!("{t:.6},0.1,0.2,9.8,0.001,0,0.002\n")
        })
        .collect();
    let (code, stdout, stderr) = run(&[&temp_file("one-step.csv", &format!("{csv}{still}"))]);
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(code, 1, "{stdout}");
    assert_eq!(json["strides"].as_array().unwrap().len(), 0);
    let reason = json["reason"].as_str().unwrap();
    assert!(!reason.is_empty() && stderr.contains(reason), "{reason} / {stderr}");
}

/// A module log (the Limbs demo's walk, written as the firmware logs) is read like its CSV: the
/// strides of the walk, on the log's own time axis.
#[test]
fn gait_cli_reads_a_module_log() {
    let log = concat!(env!("CARGO_MANIFEST_DIR"), "/../web/public/demo/limbs/walk/foot.BIN");
    let (code, stdout, stderr) = run(&[std::path::Path::new(log)]);
    assert_eq!(code, 0, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let strides = json["strides"].as_array().unwrap();
    assert!(strides.len() >= 10, "{} strides", strides.len());
    let stance = json["stance_pct"]["mean"].as_f64().unwrap();
    assert!((55.0..70.0).contains(&stance), "stance {stance} %");
}
