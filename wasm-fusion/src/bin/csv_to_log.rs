//! `csv_to_log IN.csv[.gz] OUT.BIN [--node N] [--every K] [--nodes M] [--duration S]`: write a BROAD-layout CSV recording as a module log
//! file (docs/protocol.md, "SD log files"), quantised to LSM9DS0 counts at the ranges a limb module
//! uses (±8 g, ±2000 °/s, ±4 gauss). The on-board quaternion is Madgwick (β = 0.12) run on the
//! quantised samples, as the firmware would; a STATUS frame follows every second. `--every K`
//! keeps every K-th sample (e.g. 3 turns BROAD's 285.7 Hz into the module's ≈ 100 Hz).
//! `--nodes M` writes M modules (node ids N, N+1, …) interleaved in one file, as the app records a
//! live session; module k plays the recording from a different start. `--duration S` loops the
//! recording to S seconds (for benchmarks with hour-long sessions).
//! Used to make the bundled demo log; also handy to analyse other devices' data as logs.

use std::io::Read;

use wasm_fusion::filters::madgwick::{Madgwick, MadgwickSettings};
use wasm_fusion::filters::{MargSample, OrientationFilter};
use wasm_fusion::log::broad_csv;
use wasm_fusion::log::physical_units::STANDARD_GRAVITY_M_S2;
use wasm_fusion::protocol::encode;
use wasm_fusion::protocol::frame::{PROTOCOL_REVISION, PROTOCOL_VERSION};
use wasm_fusion::protocol::messages::{
    sample_flags, Calibration, DeviceInfo, LogStart, Message, Reply, Sample, Status,
};

const ACC_MG_PER_LSB: f32 = 0.244; // ±8 g
const GYR_MDPS_PER_LSB: f32 = 70.0; // ±2000 °/s
const MAG_MGAUSS_PER_LSB: f32 = 0.16; // ±4 gauss

fn counts(v: f64, per_lsb: f64) -> i16 {
    (v / per_lsb).round().clamp(i16::MIN as f64, i16::MAX as f64) as i16
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let option = |name: &str, default: usize| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .map_or(default, |v| v.parse().unwrap_or_else(|_| panic!("{name} takes a number")))
    };
    let node_id = u8::try_from(option("--node", 1)).expect("--node takes 0…255");
    let every = option("--every", 1).max(1);
    let nodes = option("--nodes", 1).max(1);
    let duration_s = option("--duration", 0) as f64;
    let paths: Vec<&String> = args.iter().filter(|a| !a.starts_with("--") && a.parse::<usize>().is_err()).collect();
    let [input, output] = paths[..] else {
        eprintln!("usage: csv_to_log IN.csv[.gz] OUT.BIN [--node N] [--every K] [--nodes M] [--duration S]");
        std::process::exit(2);
    };
    let bytes = std::fs::read(input).unwrap_or_else(|e| panic!("{input}: {e}"));
    let mut text = String::new();
    if bytes.starts_with(&[0x1f, 0x8b]) {
        flate2::read::MultiGzDecoder::new(&bytes[..]).read_to_string(&mut text).expect("gunzip");
    } else {
        text = String::from_utf8(bytes).expect("UTF-8 CSV");
    }
    let rec = broad_csv::parse(&text).unwrap_or_else(|e| panic!("{input}: {e}"));
    let info = DeviceInfo {
        reply: Reply::NONE,
        fw_version: [0, 2, 0],
        protocol_version: PROTOCOL_VERSION,
        serial: *b"CSV-IMPORT01",
        node_id,
        hw_flags: 0,
        acc_range_g: 8,
        mag_range_gauss: 4,
        gyr_range_dps: 2000,
        acc_mg_per_lsb: ACC_MG_PER_LSB,
        gyr_mdps_per_lsb: GYR_MDPS_PER_LSB,
        mag_mgauss_per_lsb: MAG_MGAUSS_PER_LSB,
        max_rate_hz: 100,
        protocol_revision: PROTOCOL_REVISION,
    };
    let kept: Vec<usize> = (0..rec.len()).step_by(every).collect();
    let span_s = rec.t_s[kept[kept.len() - 1]] - rec.t_s[0];
    let rate_hz = ((kept.len() - 1) as f64 / span_s).round().min(255.0) as u8;
    let t0_us = 1_000_000u64; // the module logs device time since boot
    let mut out = vec![0u8];
    let mut seq = vec![0u8; nodes];
    let mut put = |m: Message, node: usize, out: &mut Vec<u8>| {
        out.extend(encode(&m, seq[node]));
        seq[node] = seq[node].wrapping_add(1);
    };
    put(Message::LogStart(LogStart { log_format: 1, file_no: 1, t_us: t0_us, rate_hz, session_id: 0 }), 0, &mut out);
    put(Message::DeviceInfo(info), 0, &mut out);
    put(Message::Calibration { reply: Reply::NONE, block: Calibration::identity() }, 0, &mut out);
    let (acc_ms2_per_lsb, gyr_rad_s_per_lsb, mag_ut_per_lsb) = (
        f64::from(ACC_MG_PER_LSB) * 1e-3 * STANDARD_GRAVITY_M_S2,
        f64::from(GYR_MDPS_PER_LSB) * 1e-3 * std::f64::consts::PI / 180.0,
        f64::from(MAG_MGAUSS_PER_LSB) * 0.1,
    );
    let step_s = span_s / (kept.len() - 1) as f64;
    let steps = if duration_s > 0.0 { (duration_s / step_s).round() as usize } else { kept.len() };
    let mut filters: Vec<Madgwick> = (0..nodes).map(|_| Madgwick::new(MadgwickSettings::default())).collect();
    let mut next_status_s = 1.0;
    for step in 0..steps {
        let t_s = step as f64 * step_s;
        let t_us = t0_us + (t_s * 1e6).round() as u64;
        for (k, madgwick) in filters.iter_mut().enumerate() {
            let i = kept[(step + k * kept.len() / nodes) % kept.len()];
            let v = |a: &[f32], per: f64| [0, 1, 2].map(|c| counts(f64::from(a[3 * i + c]), per));
            let acc = v(&rec.acc_m_s2, acc_ms2_per_lsb);
            let gyr = v(&rec.gyr_rad_s, gyr_rad_s_per_lsb);
            let mag = if rec.mag_ut.is_empty() { [0; 3] } else { v(&rec.mag_ut, mag_ut_per_lsb) };
            let back = |c: [i16; 3], per: f64| c.map(|x| f64::from(x) * per);
            madgwick.update(&MargSample {
                t_s,
                acc_m_s2: back(acc, acc_ms2_per_lsb),
                gyr_rad_s: back(gyr, gyr_rad_s_per_lsb),
                mag_ut: back(mag, mag_ut_per_lsb),
            });
            let q = madgwick.orientation();
            let node_id = node_id.wrapping_add(k as u8);
            put(
                Message::Sample(Sample {
                    t_us,
                    node_id,
                    flags: sample_flags::LOGGING,
                    acc,
                    gyr,
                    mag,
                    temp_cdeg: 2500,
                    quat_wxyz: [q.w as f32, q.i as f32, q.j as f32, q.k as f32],
                }),
                k,
                &mut out,
            );
        }
        if t_s >= next_status_s {
            next_status_s += 1.0;
            for k in 0..nodes {
                // A battery slowly discharging from 4.1 V, so the summary has something to show.
                let battery_mv = (4100.0 - 0.5 * t_s).max(3300.0) as u16;
                let node_id = node_id.wrapping_add(k as u8);
                put(
                    Message::Status(Status {
                        reply: Reply::NONE,
                        t_us,
                        battery_mv,
                        charging: false,
                        power_good: false,
                        sd_state: 2,
                        samples_dropped: 0,
                        rx_errors: 0,
                        rate_hz,
                        node_id,
                        flags: 0b10,
                        log_file: 1,
                    }),
                    k,
                    &mut out,
                );
            }
        }
    }
    std::fs::write(output, &out).unwrap_or_else(|e| panic!("{output}: {e}"));
    eprintln!("{output}: {nodes} × {steps} samples at {rate_hz} Hz, {} bytes", out.len());
}
