//! The importers (`log::import`) on files in each tool's own layout (tests/vectors/import, see
//! its SOURCES.md): a real x-IMU3 GUI export and OpenSense's tutorial orientations, and files
//! written by hand in the documented layouts of Xsens MT Manager, phyphox and Sensor Logger,
//! through the entries the app and the CLIs use (`log::recording::open`, `open_files` for the files
//! of one session).

use wasm_fusion::log::import::{self, generic_csv, opensim_sto, ColumnMapping};
use wasm_fusion::log::recording::{open, open_files, RecordingReader};

fn vector(name: &str) -> Vec<u8> {
    let path = format!("{}/../tests/vectors/import/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn text(name: &str) -> String {
    String::from_utf8(vector(name)).unwrap()
}

fn close(a: f32, b: f64, tol: f64) -> bool {
    (f64::from(a) - b).abs() <= tol
}

/// The hand-made fixtures' motion (make_fixtures.py): 0.5 rad/s about z, gravity along +z.
fn check_turn(samples: &wasm_fusion::log::physical_units::PhysicalSamples, name: &str) {
    let n = samples.t_s.len();
    assert_eq!(n, 200, "{name}");
    assert!((samples.t_s[1] - 0.01).abs() < 1e-6, "{name}: {}", samples.t_s[1]);
    assert!((samples.t_s[n - 1] - 1.99).abs() < 1e-6, "{name}: {}", samples.t_s[n - 1]);
    assert!(close(samples.acc_m_s2[2], 9.80665, 1e-4), "{name}: acc z {}", samples.acc_m_s2[2]);
    assert!(close(samples.gyr_rad_s[3 * 7 + 2], 0.5, 1e-4), "{name}: gyr z {}", samples.gyr_rad_s[3 * 7 + 2]);
}

#[test]
fn x_imu3_gui_export_reads_its_units_from_the_header() {
    let r = open(&vector("x-imu3-inertial.csv")).unwrap();
    assert_eq!(r.importer, Some(import::x_imu3_csv::NAME));
    let s = &r.modules[0].samples;
    assert_eq!(s.t_s.len(), 300);
    // Timestamp (us) 19150794 → 19170785: 20 ms, the module's 50 Hz.
    assert!((s.t_s[1] - 0.019991).abs() < 1e-9, "{}", s.t_s[1]);
    // Accelerometer Z (g) 0.996598 → m/s²; Gyroscope X (deg/s) 0.013032 → rad/s.
    assert!(close(s.acc_m_s2[2], 0.996598 * 9.80665, 1e-4));
    assert!(close(s.gyr_rad_s[0], 0.013032_f64.to_radians(), 1e-7));
    assert!(s.mag.is_empty() && s.mag_unit.is_none(), "the GUI writes the magnetometer to its own file");
    assert!((r.modules[0].rate_hz() - 50.0).abs() < 1.0, "{}", r.modules[0].rate_hz());
}

#[test]
fn xsens_exports_time_by_sample_time_fine_or_packet_counter() {
    let r = open(&vector("xsens-mt-manager.txt")).unwrap();
    assert_eq!(r.importer, Some(import::xsens_mt_export::NAME));
    let s = &r.modules[0].samples;
    check_turn(s, "SampleTimeFine (wraps at 2³²)");
    assert!(close(s.mag[0], 0.4, 1e-6), "Mag in arbitrary units: {}", s.mag[0]);
    assert_eq!(s.onboard_enu_wxyz.len(), 800, "the Xsens orientation is the on-board track");
    let r = open(&vector("xsens-mtw-packet-counter.txt")).unwrap();
    check_turn(&r.modules[0].samples, "PacketCounter at 100 Hz (wraps at 2¹⁶)");
    let no_rate = text("xsens-mtw-packet-counter.txt").replace("// Update Rate: 100.0Hz\n", "");
    let e = open(no_rate.as_bytes()).unwrap_err();
    assert!(e.contains("Update Rate"), "{e}");
}

#[test]
fn phyphox_exports_open_when_both_sensors_are_in_the_file() {
    let r = open(&vector("phyphox-acc-gyr-mag.csv")).unwrap();
    assert_eq!(r.importer, Some(import::phyphox_csv::NAME));
    check_turn(&r.modules[0].samples, "phyphox");
    assert!(close(r.modules[0].samples.mag[0], 20.0, 1e-4));
    let e = open(&vector("phyphox-gyroscope-semicolon.csv")).unwrap_err();
    assert!(e.contains("the gyroscope but not the accelerometer"), "{e}");
}

#[test]
fn a_sensor_logger_file_alone_is_told_which_files_of_its_export_it_needs() {
    let e = open_files(&[("Gyroscope.csv", &vector("sensor-logger-Gyroscope.csv"))]).unwrap_err();
    assert!(e.starts_with("Gyroscope.csv: "), "{e}");
    assert!(e.contains("open TotalAcceleration.csv of the same export together with this"), "{e}");
    assert!(e.contains("and Magnetometer.csv for the heading"), "{e}");
    let e = open(&vector("sensor-logger-Gyroscope.csv")).unwrap_err(); // no name: which sensor is unknown
    assert!(e.contains("TotalAcceleration.csv and Gyroscope.csv"), "{e}");
    let e = open_files(&[
        ("sensor-logger-Magnetometer.csv", &vector("sensor-logger-Magnetometer.csv")),
        ("sensor-logger-Gyroscope.csv", &vector("sensor-logger-Gyroscope.csv")),
    ])
    .unwrap_err();
    assert!(e.contains("open sensor-logger-TotalAcceleration.csv of the same export"), "{e}");
    assert!(!e.contains("for the heading"), "{e}");
}

#[test]
fn the_files_of_a_sensor_logger_export_open_together_as_one_module() {
    let names = ["TotalAcceleration", "Gyroscope", "Magnetometer"];
    let files: Vec<(String, Vec<u8>)> =
        names.iter().map(|n| (format!("sensor-logger-{n}.csv"), vector(&format!("sensor-logger-{n}.csv")))).collect();
    // The export's other files (not used by the fusion) may come along.
    let location = "time,seconds_elapsed,bearingAccuracy,speedAccuracy,altitude,longitude,latitude\n\
                    1700000000000000000,0,1,1,200,-85.5,43.1\n";
    let metadata = "version,device name,recording epoch time,recording time,recording timezone,platform,appVersion,\
                    device id,sensors,sampleRateMs\n3,Pixel,1700000000000,2023-11-14_22-13-20,UTC,android,1.30,\
                    abc,TotalAcceleration|Gyroscope|Magnetometer,10|10|10\n";
    let mut list: Vec<(&str, &[u8])> = files.iter().map(|(n, b)| (n.as_str(), b.as_slice())).collect();
    list.insert(1, ("sensor-logger-Location.csv", location.as_bytes()));
    list.push(("Metadata.csv", metadata.as_bytes()));
    let r = open_files(&list).unwrap();
    assert_eq!(r.importer, Some(import::sensor_logger_csv::NAME));
    assert_eq!(r.modules.len(), 1);
    assert_eq!(r.modules[0].file_name, "Sensor Logger: sensor-logger");
    let s = &r.modules[0].samples;
    check_turn(s, "Sensor Logger");
    assert!(close(s.mag[0], 20.0, 1e-4), "x, y, z from the z, y, x columns: {}", s.mag[0]);
    assert_eq!(s.mag_unit, Some(wasm_fusion::log::physical_units::MagUnit::Microtesla));

    // Sensors at other rates and phases (as phones sample them): the nearest sample at each
    // accelerometer time. Here the gyroscope is late by 3 ms and the magnetometer at half rate.
    let shift = |text: &str, dt_s: f64, every: usize| -> String {
        let mut lines = text.lines();
        let mut out = vec![lines.next().unwrap().to_string()];
        for (_, l) in lines.enumerate().filter(|(i, _)| i % every == 0) {
            let mut c: Vec<String> = l.split(',').map(str::to_string).collect();
            c[1] = format!("{:.6}", c[1].parse::<f64>().unwrap() + dt_s);
            out.push(c.join(","));
        }
        out.join("\n")
    };
    let gyr = shift(&text("sensor-logger-Gyroscope.csv"), 0.003, 1);
    let mag = shift(&text("sensor-logger-Magnetometer.csv"), 0.0, 2);
    let acc = vector("sensor-logger-TotalAcceleration.csv");
    let r = open_files(&[
        ("walk/Magnetometer.csv", mag.as_bytes()),
        ("walk/Gyroscope.csv", gyr.as_bytes()),
        ("walk/TotalAcceleration.csv", &acc),
    ])
    .unwrap();
    let s = &r.modules[0].samples;
    assert_eq!(r.modules[0].file_name, "Sensor Logger: walk");
    check_turn(s, "resampled");
    // Sample 1 (10 ms) lies between the half-rate magnetometer's samples at 0 and 20 ms: the later.
    assert_eq!(s.mag[3..6], s.mag[6..9]);
    assert_ne!(s.mag[3..6], s.mag[0..3]);

    // Without TotalAcceleration.csv: Accelerometer.csv (no gravity) plus Gravity.csv.
    let user = text("sensor-logger-Gyroscope.csv"); // 0.5 along z: a made-up user acceleration
    let r =
        open_files(&[("Accelerometer.csv", user.as_bytes()), ("Gravity.csv", &acc), ("Gyroscope.csv", gyr.as_bytes())])
            .unwrap();
    assert!(close(r.modules[0].samples.acc_m_s2[2], 9.80665 + 0.5, 1e-4), "{}", r.modules[0].samples.acc_m_s2[2]);

    // Two exports (named apart) are two modules; two files of one sensor are refused.
    let two = open_files(&[
        ("left-TotalAcceleration.csv", &acc),
        ("right-TotalAcceleration.csv", &acc),
        ("left-Gyroscope.csv", gyr.as_bytes()),
        ("right-Gyroscope.csv", gyr.as_bytes()),
    ])
    .unwrap();
    let names: Vec<&str> = two.modules.iter().map(|m| m.file_name.as_str()).collect();
    assert_eq!(names, ["Sensor Logger: left", "Sensor Logger: right"]);
    let e = open_files(&[("a/Gyroscope.csv", gyr.as_bytes()), ("a/gyroscope.csv", gyr.as_bytes())]).unwrap_err();
    assert!(e.contains("hold the same sensor"), "{e}");
    let e = open_files(&[("renamed.csv", gyr.as_bytes()), ("TotalAcceleration.csv", &acc)]).unwrap_err();
    assert!(e.contains("'renamed.csv' holds x, y, z samples, but its name does not say which sensor"), "{e}");
}

#[test]
fn opensense_orientations_open_as_one_module_per_imu_and_write_back_the_same() {
    let sto = text("opensense-placement_orientations.sto");
    let mut r = open(sto.as_bytes()).unwrap();
    r.set_file_name("placement.sto");
    assert_eq!(r.modules.len(), 8);
    assert_eq!(r.modules[2].file_name, "placement.sto: tibia_r_imu");
    assert!(close(r.modules[0].samples.onboard_enu_wxyz[0], 0.5105588968224414, 1e-7));
    let table = opensim_sto::parse(&sto).unwrap();
    let tracks: Vec<Vec<f32>> = table.wxyz.iter().map(|q| q.iter().map(|&v| v as f32).collect()).collect();
    let refs: Vec<&[f32]> = tracks.iter().map(Vec::as_slice).collect();
    let written = opensim_sto::write(table.data_rate_hz, &table.t_s, &table.names, &refs).unwrap();
    assert!(written.starts_with("DataRate=100.000000\nDataType=Quaternion\nversion=3\nOpenSimVersion="));
    let back = opensim_sto::parse(&written).unwrap();
    assert_eq!(back.names, table.names);
    for (a, b) in back.wxyz.iter().flatten().zip(table.wxyz.iter().flatten()) {
        assert!((a - b).abs() < 1e-7);
    }
    let e =
        open(b"Coordinates\nversion=1\nnRows=1\ninDegrees=yes\nendheader\ntime\tknee_angle_r\n0\t10\n").unwrap_err();
    assert!(e.contains("DataType=Quaternion"), "{e}");
}

#[test]
fn a_csv_of_unknown_columns_is_mapped_by_its_values() {
    let csv = vector("unknown-columns.csv");
    let e = open(&csv).unwrap_err();
    assert!(e.starts_with(import::NEEDS_MAPPING), "{e}");
    let mut reader = RecordingReader::new();
    reader.push(&csv);
    let p = reader.column_proposal().expect("a proposal");
    let m = p.mapping.expect("a mapping");
    assert_eq!(m.to_text(), "time=0 ms; acc=1,2,3 g; gyr=4,5,6 deg/s");
    assert_eq!(ColumnMapping::parse(&m.to_text()).unwrap(), m);
    let r = reader.finish_with_mapping(Some(&m)).unwrap();
    check_turn(&r.modules[0].samples, "mapped");
    assert_eq!(r.importer, Some(generic_csv::NAME));
}

#[test]
fn names_say_more_than_values() {
    let csv =
        "Timestamp [ms],AccX [m/s^2],AccY [m/s^2],AccZ [m/s^2],GyroX [dps],GyroY [dps],GyroZ [dps],MagX,MagY,MagZ\n\
               0,0,0,9.8,0,0,1,20,0,-40\n10,0,0,9.8,0,0,1,20,0,-40\n20,0,0,9.8,0,0,1,20,0,-40\n";
    let t = import::text_table::TextTable::parse(csv).unwrap();
    let m = generic_csv::propose(&t).mapping.unwrap();
    assert_eq!(m.to_text(), "time=0 ms; acc=1,2,3 m/s^2; gyr=4,5,6 deg/s; mag=7,8,9 uT");
}

#[test]
fn files_that_cannot_be_mapped_say_why() {
    let why = |csv: &str| {
        let mut r = RecordingReader::new();
        r.push(csv.as_bytes());
        r.column_proposal().and_then(|p| p.problem).unwrap_or_default()
    };
    assert!(why("a,b,c\n1,2,3\n2,3,4\n").contains("3 numeric columns"));
    assert!(why("a,b,c,d,e,f,g\n1,2,3,4,5,6,7\n").contains("fewer than two rows"));
    assert!(why("a,b,c,d,e,f,g\n5,1,0,0,0,0,0\n4,1,0,0,0,0,0\n").contains("increases"));
    let e = open(b"a,b,c\n1,2,3\n2,3,4\n").unwrap_err();
    assert!(e.contains("cannot be mapped") && e.contains("3 numeric columns"), "{e}");
    let e = ColumnMapping::parse("time=0 s; acc=1,2 g; gyr=4,5,6 deg/s").unwrap_err();
    assert!(e.contains("three columns"), "{e}");
    let e = ColumnMapping::parse("time=0 s; acc=1,2,3 furlong; gyr=4,5,6 deg/s").unwrap_err();
    assert!(e.contains("furlong"), "{e}");
    let t = import::text_table::TextTable::parse("a,b,c\n1,2,3\n").unwrap();
    let m = ColumnMapping::parse("time=0 s; acc=1,2,3 g; gyr=4,5,6 deg/s").unwrap();
    assert!(generic_csv::read(&t, &m).unwrap_err().contains("does not exist"));
}

#[test]
fn the_importers_never_panic_on_cut_or_garbled_files() {
    for name in [
        "x-imu3-inertial.csv",
        "xsens-mt-manager.txt",
        "phyphox-acc-gyr-mag.csv",
        "opensense-placement_orientations.sto",
    ] {
        let bytes = vector(name);
        for cut in (0..bytes.len()).step_by(97) {
            let _ = open(&bytes[..cut]);
            let mut garbled = bytes.clone();
            garbled[cut] = b'x';
            let _ = open(&garbled);
        }
    }
}

#[test]
fn an_orientation_table_has_no_samples_to_fuse_but_its_own_orientations() {
    let r = open(&vector("opensense-placement_orientations.sto")).unwrap();
    let m = &r.modules[0];
    assert!(m.samples.acc_m_s2.iter().all(|v| v.is_nan()), "no sensor samples: NaN, never zeros");
    // The filters skip the NaN samples (sample guard) instead of failing or inventing motion.
    let out = wasm_fusion::filters::registry::run_batch(
        "madgwick",
        "",
        &m.series(),
        wasm_fusion::orientation::EarthFrame::Enu,
    )
    .unwrap();
    assert_eq!(out.quat_wxyz.len(), 4);
}
