//! End-to-end check of a sensor module over its link, decoded with this crate's protocol
//! decoder: run by firmware/test.sh against the QEMU build (simulated sensor with known
//! motion), but it speaks only the protocol, so it works on any device behind a byte stream.
//!
//! Usage: `device_link_check <unix-socket-path>`. Exit code 0 = every check passed.
//!
//! Checks: device info, streaming at the set rate with µs timestamps and no lost frames,
//! NACKs for bad commands and silence for garbage, the calibration round trip (CAL_SET →
//! CAL_ACK → CAL_GET bit-exact), and that injected sensor errors (test-only command) move the
//! on-board orientation away from the known truth while the calibration that undoes them
//! brings it back; the six accelerometer positions held by `sim_set_pose` read ±1 g on their
//! axis, the error model shows in the raw counts as M · ideal + offset, and the tumble turns at
//! its rate; a gyroscope with sensitivity errors (`sim_set_gyr_matrix`) reads true rates through a
//! format-2 calibration's matrix. First of all, the device vectors (tests/vectors/protocol/device/, docs/protocol.md's
//! rules for a device as requests and the answers they must get) are replayed, each after a
//! `reboot` (what they assume: a device fresh from boot with nothing saved; the one that saves
//! runs last).

#[cfg(unix)]
fn main() {
    link::main()
}

/// Unix sockets only (the wasm32 test builds compile every bin of the crate).
#[cfg(not(unix))]
fn main() {
    eprintln!("device_link_check needs unix sockets");
    std::process::exit(2);
}

#[cfg(unix)]
mod link {
    use std::io::{Read, Write};
    use std::os::unix::net::UnixStream;
    use std::time::{Duration, Instant};

    use wasm_fusion::json::Json;
    use wasm_fusion::log::physical_units::SensorModels;
    use wasm_fusion::orientation::{angle_between, orientation_from_wxyz, EulerZyx};
    use wasm_fusion::protocol::describe::message_json;
    use wasm_fusion::protocol::frame::PROTOCOL_VERSION;
    use wasm_fusion::protocol::messages::{
        msg_type, nack_reason, sim_motion, Calibration, Command, DeviceInfo, Message, SimErrorModel, CAL_FORMAT,
        CAL_FORMAT_GYR_MATRIX,
    };
    use wasm_fusion::protocol::{encode, Decoded, Decoder};

    struct Link {
        sock: UnixStream,
        dec: Decoder,
        inbox: Vec<Decoded>,
        seq: u8,
    }

    impl Link {
        fn send(&mut self, m: Message) -> u8 {
            let seq = self.seq;
            self.seq = self.seq.wrapping_add(1);
            self.sock.write_all(&encode(&m, seq)).expect("write");
            seq
        }
        fn send_raw(&mut self, bytes: &[u8]) {
            self.sock.write_all(bytes).expect("write");
        }
        fn command(&mut self, c: Command) -> u8 {
            self.send(Message::Command(c))
        }
        /// Read for up to `timeout`, until `pred` matches a received message (returned).
        fn wait_for(&mut self, timeout: Duration, mut pred: impl FnMut(&Decoded) -> bool) -> Option<Decoded> {
            let end = Instant::now() + timeout;
            let mut buf = [0u8; 4096];
            loop {
                if let Some(i) = self.inbox.iter().position(&mut pred) {
                    let d = self.inbox[i];
                    self.inbox.drain(..=i);
                    return Some(d);
                }
                if Instant::now() >= end {
                    return None;
                }
                match self.sock.read(&mut buf) {
                    Ok(0) => return None,
                    Ok(n) => self.dec.push(&buf[..n], &mut self.inbox),
                    Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => {}
                    Err(e) => panic!("read: {e}"),
                }
            }
        }
        /// Collect `n` samples (device time order).
        fn samples(&mut self, n: usize) -> Vec<(u8, wasm_fusion::protocol::messages::Sample)> {
            let mut out = Vec::new();
            while out.len() < n {
                match self.wait_for(Duration::from_secs(20), |d| matches!(d.message, Message::Sample(_))) {
                    Some(Decoded { seq, message: Message::Sample(s), .. }) => out.push((seq, s)),
                    _ => panic!("no samples (got {} of {n})", out.len()),
                }
            }
            out
        }
        /// The answer to request `seq` (ACK, NACK, STATUS, CALIBRATION, CAL_ACK), matched by the
        /// request it names: never an unasked STATUS (one a second while streaming) or a stale
        /// answer. None when nothing answers within `timeout`.
        fn answer_to(&mut self, seq: u8, timeout: Duration) -> Option<Message> {
            self.wait_for(timeout, |d| {
                let r = d.message.reply();
                r.is_answer() && r.req_seq == seq
            })
            .map(|d| d.message)
        }
        fn reply_to(&mut self, seq: u8) -> Message {
            self.answer_to(seq, Duration::from_secs(20))
                .unwrap_or_else(|| fail(&format!("no answer to request seq {seq} within 20 s")))
        }
        fn expect_ack(&mut self, seq: u8, what: &str) {
            match self.reply_to(seq) {
                Message::Ack(_) => println!("ok   {what}: ACK"),
                m => fail(&format!("{what}: expected ACK, got {m:?}")),
            }
        }
        fn expect_nack(&mut self, seq: u8, reason: u8, what: &str) {
            match self.reply_to(seq) {
                Message::Nack(n) if n.reason == reason => {
                    println!("ok   {what}: NACK {}", nack_reason::NAMES[reason as usize])
                }
                m => fail(&format!("{what}: expected NACK {}, got {m:?}", nack_reason::NAMES[reason as usize])),
            }
        }
        /// Drop what has been received so far (stale samples before a change).
        fn flush(&mut self) {
            self.wait_for(Duration::from_millis(300), |_| false);
            self.inbox.clear();
        }
    }

    /// Every member of `want` is in `got` with that value (numbers as f32, the wire type of every
    /// float); `{"set": m, "clear": n}` stands for a number with the bits of m set and of n clear.
    fn subset(want: &Json, got: &Json) -> Result<(), String> {
        fn same(a: &Json, b: &Json) -> bool {
            match (a, b) {
                (Json::Num(x), Json::Num(y)) => *x as f32 == *y as f32,
                (Json::Arr(x), Json::Arr(y)) => x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same(p, q)),
                _ => a == b,
            }
        }
        let Json::Obj(members) = want else { return Err("expected answer is not an object".into()) };
        for (key, w) in members {
            let g = got.get(key).ok_or_else(|| format!("{key}: missing"))?;
            let bits = (w.get("set").and_then(Json::as_f64), w.get("clear").and_then(Json::as_f64), g.as_f64());
            let ok = match bits {
                (Some(set), Some(clear), Some(v)) => {
                    let (v, set, clear) = (v as u32, set as u32, clear as u32);
                    v & set == set && v & clear == 0
                }
                _ => same(w, g),
            };
            if !ok {
                return Err(format!("{key}: expected {}, got {}", w.compact(), g.compact()));
            }
        }
        Ok(())
    }

    fn from_hex(s: &str) -> Vec<u8> {
        (0..s.len() / 2).map(|i| u8::from_str_radix(&s[2 * i..2 * i + 2], 16).unwrap()).collect()
    }

    /// Replay every device vector on a device just rebooted: each step's bytes in, exactly its
    /// expected answers out, in order (then 200 ms for any extra one), and the next SAMPLE if the
    /// step names one.
    fn device_vectors(link: &mut Link) {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/vectors/protocol/device");
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| fail(&format!("{dir}: {e}")))
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect();
        // Saving leaves a set in flash, which the others must not find.
        files.sort_by_key(|p| (p.file_stem().is_some_and(|n| n == "saving"), p.clone()));
        check(files.len() >= 6, &format!("{} device vector files", files.len()));
        for path in files {
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let v =
                Json::parse(&std::fs::read_to_string(&path).unwrap()).unwrap_or_else(|e| fail(&format!("{name}: {e}")));
            let s = link.command(Command::Reboot);
            link.expect_ack(s, &format!("{name}: reboot first"));
            std::thread::sleep(Duration::from_millis(1500));
            link.flush();
            let steps = v.get("steps").and_then(Json::as_array).unwrap_or_else(|| fail(&format!("{name}: no steps")));
            for step in steps {
                let note = step.get("note").and_then(Json::as_str).unwrap_or("");
                let expect = step.get("expect").and_then(Json::as_array).unwrap_or(&[]);
                link.inbox.clear();
                link.send_raw(&from_hex(step.get("send").and_then(Json::as_str).unwrap_or("")));
                let mut answers = Vec::new();
                let mut after_answers = Vec::new();
                // Generous: save_calibration's 1 s flash erase costs little real time in QEMU
                // (the image sleeps through it), but a loaded machine slows everything.
                let end = Instant::now() + Duration::from_secs(20);
                let mut extra_until = None;
                loop {
                    let now = Instant::now();
                    if extra_until.is_some_and(|t| now >= t) || (extra_until.is_none() && now >= end) {
                        break;
                    }
                    link.wait_for(Duration::from_millis(20), |_| false);
                    for d in link.inbox.drain(..) {
                        if d.message.reply().is_answer() {
                            answers.push(d);
                        } else if answers.len() >= expect.len() {
                            after_answers.push(d);
                        }
                    }
                    if answers.len() >= expect.len() && extra_until.is_none() {
                        extra_until = Some(Instant::now() + Duration::from_millis(200));
                    }
                }
                if answers.len() != expect.len() {
                    let got: Vec<String> = answers.iter().map(|d| message_json(d).compact()).collect();
                    fail(&format!("{name}, {note}: {} answers, expected {}: {got:?}", answers.len(), expect.len()));
                }
                for (want, got) in expect.iter().zip(&answers) {
                    subset(want, &message_json(got)).unwrap_or_else(|e| fail(&format!("{name}, {note}: {e}")));
                }
                if let Some(want) = step.get("sample") {
                    let sample = after_answers
                        .into_iter()
                        .find(|d| matches!(d.message, Message::Sample(_)))
                        .or_else(|| link.wait_for(Duration::from_secs(2), |d| matches!(d.message, Message::Sample(_))));
                    let sample = sample.unwrap_or_else(|| fail(&format!("{name}, {note}: no SAMPLE")));
                    subset(want, &message_json(&sample))
                        .unwrap_or_else(|e| fail(&format!("{name}, {note}: sample {e}")));
                }
            }
            println!("ok   device vectors {name}: {} steps, each answered as written", steps.len());
        }
        // Back to a fresh boot (the saved set stays) for the checks below.
        let s = link.command(Command::Reboot);
        link.expect_ack(s, "reboot after the device vectors");
        std::thread::sleep(Duration::from_millis(1500));
        link.flush();
    }

    fn fail(msg: &str) -> ! {
        eprintln!("FAIL {msg}");
        std::process::exit(1);
    }

    fn check(ok: bool, msg: &str) {
        if ok {
            println!("ok   {msg}");
        } else {
            fail(msg);
        }
    }

    /// The calibration that undoes the simulated sensor's scale factors (counts → g, unit field).
    fn true_calibration(acc_offset_g: [f32; 3]) -> Calibration {
        let mut c = Calibration::identity();
        c.acc_x = [0.0; 12];
        c.acc_x[0] = 0.061e-3;
        c.acc_x[4] = 0.061e-3;
        c.acc_x[8] = 0.061e-3;
        c.acc_x[9..12].copy_from_slice(&acc_offset_g);
        c.mag_mr = [0.0; 9];
        let k = 0.08e-3 / 0.4561;
        c.mag_mr[0] = k;
        c.mag_mr[4] = k;
        c.mag_mr[8] = k;
        c.seq = 42;
        c.crc = c.computed_crc();
        c
    }

    /// Degrees between the on-board orientation of the latest samples and the simulator's truth
    /// for the still profile (yaw 30°, pitch −5°, roll 10°; sim/sim_motion.c).
    fn still_error_deg(link: &mut Link) -> f64 {
        let truth = EulerZyx::from_degrees(30.0, -5.0, 10.0).to_orientation();
        let s = link.samples(10);
        let q = s.last().unwrap().1.quat_wxyz;
        let q = orientation_from_wxyz([q[0] as f64, q[1] as f64, q[2] as f64, q[3] as f64]).expect("unit quaternion");
        angle_between(&q, &truth).to_degrees()
    }

    /// Mean raw accelerometer and magnetometer counts of the next `n` samples after a change.
    fn mean_counts(link: &mut Link, n: usize) -> ([f64; 3], [f64; 3]) {
        link.flush();
        let s = link.samples(n);
        let mut acc = [0.0; 3];
        let mut mag = [0.0; 3];
        for (_, x) in &s {
            for k in 0..3 {
                acc[k] += x.acc[k] as f64 / n as f64;
                mag[k] += x.mag[k] as f64 / n as f64;
            }
        }
        (acc, mag)
    }

    /// A simulated gyroscope with sensitivity and cross-axis errors (sim_set_gyr_matrix): its raw
    /// rates read M · ideal; after a format-2 CAL_SET with G = M⁻¹ the set in force (read back by
    /// CAL_GET) turns the streamed rates into the true spin, through the model the app applies
    /// to a module's samples (log/physical_units.rs), while the format-1 set leaves M's error.
    fn gyroscope_matrix(link: &mut Link, info: &DeviceInfo, format_1: &Calibration) {
        const SPIN_DPS: f64 = 90.0;
        let m = [1.03f32, 0.012, -0.008, -0.011, 0.975, 0.009, 0.007, -0.01, 1.03];
        let s = link.command(Command::SimSetGyrMatrix { gyr_matrix: [1.0, 0.0, 0.0, 0.0, 0.05, 0.0, 0.0, 0.0, 1.0] });
        link.expect_nack(s, nack_reason::BAD_ARGUMENT, "sim_set_gyr_matrix with determinant 0.05");
        let s = link.command(Command::SimSetGyrMatrix { gyr_matrix: m });
        link.expect_ack(s, "sim_set_gyr_matrix (gains +3 %, −2.5 %, +3 %, cross-axis ≈ 0.6°)");
        let s = link.command(Command::SimSetPose { quat_wxyz: [1.0, 0.0, 0.0, 0.0] });
        link.expect_ack(s, "sim_set_pose Z up");
        let s = link.command(Command::SimSetMotion { profile: sim_motion::SPIN_Z, rate_dps: SPIN_DPS as f32 });
        link.expect_ack(s, "sim_set_motion spin about z, 90 °/s");
        // Worst relative error of the streamed rates, converted with the set in force, against
        // the true spin (0, 0, 90 °/s).
        let rate_error = |link: &mut Link, cal: &Calibration| {
            link.flush();
            let s = link.samples(100);
            let models = SensorModels::new(info, Some(cal));
            let mut mean = [0.0f64; 3];
            for (_, x) in &s {
                let w = models.gyr.apply(x.gyr.map(f64::from));
                for k in 0..3 {
                    mean[k] += w[k].to_degrees() / s.len() as f64;
                }
            }
            let e = ((mean[0]).powi(2) + (mean[1]).powi(2) + (mean[2] - SPIN_DPS).powi(2)).sqrt() / SPIN_DPS;
            (e, mean)
        };
        let (before, raw) = rate_error(link, format_1);
        check(
            (0.02..0.05).contains(&before),
            &format!(
                "format-1 set: streamed rates [{:.2}, {:.2}, {:.2}] °/s, {:.2} % off the true spin",
                raw[0],
                raw[1],
                raw[2],
                100.0 * before
            ),
        );
        let g = nalgebra::Matrix3::from_row_slice(&m.map(f64::from)).try_inverse().expect("invertible");
        let mut fix = *format_1;
        fix.format = CAL_FORMAT_GYR_MATRIX;
        fix.gyr_m = std::array::from_fn(|i| g[(i / 3, i % 3)] as f32);
        fix.crc = fix.computed_crc();
        let s = link.send(Message::CalSet(fix));
        match link.answer_to(s, Duration::from_secs(10)) {
            Some(Message::CalAck(a)) => check(a.crc == fix.crc, "CAL_SET of format 2 (G = M⁻¹): CAL_ACK with its CRC"),
            m => fail(&format!("CAL_SET of format 2: {m:?}")),
        }
        let s = link.send(Message::CalGet);
        let in_force = match link.answer_to(s, Duration::from_secs(2)) {
            Some(Message::Calibration { block, .. }) => block,
            m => fail(&format!("CAL_GET after the format-2 CAL_SET: {m:?}")),
        };
        check(
            in_force.format == CAL_FORMAT_GYR_MATRIX && in_force.gyr_m == fix.gyr_m && in_force.crc_ok(),
            "CAL_GET: format 2, G bit-exact",
        );
        let (after, w) = rate_error(link, &in_force);
        check(
            after < 0.003,
            &format!(
                "format-2 set in force: streamed rates [{:.2}, {:.2}, {:.2}] °/s, {:.3} % off the true spin",
                w[0],
                w[1],
                w[2],
                100.0 * after
            ),
        );
        let s = link.command(Command::SimSetGyrMatrix { gyr_matrix: SimErrorModel::IDENTITY });
        link.expect_ack(s, "sim_set_gyr_matrix: the ideal gyroscope again");
        let s = link.command(Command::SimSetMotion { profile: sim_motion::STILL, rate_dps: 0.0 });
        link.expect_ack(s, "sim_set_motion still");
    }

    /// The six positions of the paper (sim_set_pose), the full error model and the tumble.
    fn poses_and_error_model(link: &mut Link) {
        const ONE_G: f64 = 1000.0 / 0.061; // counts
        let s = link.command(Command::SimSetErrorModel(SimErrorModel::ideal()));
        link.expect_ack(s, "sim_set_error_model: the ideal sensor again");
        let h = std::f32::consts::FRAC_1_SQRT_2;
        // name, quaternion (sensor-to-NWU), axis reading +1 g or −1 g
        let poses = [
            ("Z up", [1.0, 0.0, 0.0, 0.0], 2, 1.0),
            ("Z down", [0.0, 1.0, 0.0, 0.0], 2, -1.0),
            ("Y up", [h, h, 0.0, 0.0], 1, 1.0),
            ("Y down", [h, -h, 0.0, 0.0], 1, -1.0),
            ("X up", [h, 0.0, -h, 0.0], 0, 1.0),
            ("X down", [h, 0.0, h, 0.0], 0, -1.0),
        ];
        for (name, q, axis, sign) in poses {
            let s = link.command(Command::SimSetPose { quat_wxyz: q });
            link.expect_ack(s, &format!("sim_set_pose {name}"));
            let (acc, _) = mean_counts(link, 20);
            let ok = (0..3).all(|k| {
                let want = if k == axis { sign * ONE_G } else { 0.0 };
                (acc[k] - want).abs() < 0.01 * ONE_G
            });
            check(
                ok,
                &format!(
                    "{name}: raw accelerometer mean [{:.0}, {:.0}, {:.0}] counts is {sign:+} g on axis {axis}",
                    acc[0], acc[1], acc[2]
                ),
            );
        }
        let s = link.command(Command::SimSetPose { quat_wxyz: [0.5, 0.5, 0.5, 0.6] });
        link.expect_nack(s, nack_reason::BAD_ARGUMENT, "sim_set_pose with |q| = 1.05");

        // Z up with an error model: raw = M · ideal + offset.
        let s = link.command(Command::SimSetPose { quat_wxyz: [1.0, 0.0, 0.0, 0.0] });
        link.expect_ack(s, "sim_set_pose Z up");
        let (_, ideal_mag) = mean_counts(link, 50);
        let model = SimErrorModel {
            acc_matrix: [1.03, 0.01, -0.02, 0.015, 0.97, 0.01, 0.02, -0.01, 1.02],
            acc_offset: [300.0, -200.0, 150.0],
            gyr_offset: [40.0, -25.0, 10.0],
            mag_matrix: [1.1, 0.05, 0.0, 0.05, 0.92, 0.02, 0.0, 0.02, 1.05],
            mag_offset: [400.0, -300.0, 250.0],
        };
        let s = link.command(Command::SimSetErrorModel(model));
        link.expect_ack(s, "sim_set_error_model (acc gain/cross-axis, soft and hard iron, gyro offset)");
        let (acc, mag) = mean_counts(link, 50);
        let mut worst = 0.0f64;
        for i in 0..3 {
            let acc_want = model.acc_matrix[3 * i + 2] as f64 * ONE_G + model.acc_offset[i] as f64;
            let mag_want = (0..3).map(|j| model.mag_matrix[3 * i + j] as f64 * ideal_mag[j]).sum::<f64>()
                + model.mag_offset[i] as f64;
            worst = worst.max((acc[i] - acc_want).abs()).max((mag[i] - mag_want).abs());
        }
        check(worst < 40.0, &format!("raw counts follow M · ideal + offset (largest deviation {worst:.1} counts)"));

        // Tumble: the gyroscope reads the body rate, ≈ the spin rate.
        let s = link.command(Command::SimSetErrorModel(SimErrorModel::ideal()));
        link.expect_ack(s, "sim_set_error_model: ideal");
        let s = link.command(Command::SimSetMotion { profile: sim_motion::TUMBLE, rate_dps: 120.0 });
        link.expect_ack(s, "sim_set_motion tumble 120 °/s");
        link.flush();
        let s = link.samples(100);
        let dps = |x: &[i16; 3]| (x.iter().map(|&v| (v as f64 * 8.75e-3).powi(2)).sum::<f64>()).sqrt();
        let mean_rate = s.iter().map(|(_, x)| dps(&x.gyr)).sum::<f64>() / s.len() as f64;
        check((mean_rate - 120.0).abs() < 2.0, &format!("tumble: |gyroscope| {mean_rate:.1} °/s"));
        let s = link.command(Command::SimSetMotion { profile: sim_motion::STILL, rate_dps: 0.0 });
        link.expect_ack(s, "sim_set_motion still");
    }

    pub fn main() {
        let path = std::env::args().nth(1).unwrap_or_else(|| fail("usage: device_link_check <unix-socket>"));
        let sock = UnixStream::connect(&path).unwrap_or_else(|e| fail(&format!("connect {path}: {e}")));
        sock.set_read_timeout(Some(Duration::from_millis(100))).unwrap();
        let mut link = Link { sock, dec: Decoder::new(), inbox: Vec::new(), seq: 0 };

        // Device info. Bytes that arrive before the firmware has enabled its UART are lost, so
        // ask until it answers (a host connecting at any time does the same), each request after
        // a delimiter that ends whatever partial frame came before.
        let mut info = None;
        for _ in 0..20 {
            link.send_raw(&[0]);
            link.command(Command::GetInfo);
            info = link
                .wait_for(Duration::from_millis(500), |d| matches!(d.message, Message::DeviceInfo(_)))
                .map(|d| d.message);
            if info.is_some() {
                break;
            }
        }
        let device_info = match info {
            Some(Message::DeviceInfo(i)) => {
                check(i.protocol_version == 2 && i.hw_flags & 1 == 1, "device info: protocol 2, simulated sensor");
                check(
                    i.gyr_range_dps == 245 && (i.acc_mg_per_lsb - 0.061).abs() < 1e-6,
                    "device info: ranges and scale factors",
                );
                i
            }
            _ => fail("no DEVICE_INFO"),
        };
        device_vectors(&mut link);

        // Streaming at 100 Hz, then 50 Hz.
        let s = link.command(Command::StartStream);
        link.expect_ack(s, "start_stream");
        for rate in [100u32, 50] {
            if rate != 100 {
                let s = link.command(Command::SetRate { rate_hz: rate as u8 });
                link.expect_ack(s, "set_rate 50");
                link.flush();
            }
            let samples = link.samples(150);
            let dts: Vec<f64> = samples.windows(2).map(|w| (w[1].1.t_us - w[0].1.t_us) as f64).collect();
            let mean = dts.iter().sum::<f64>() / dts.len() as f64;
            let want = 1e6 / rate as f64;
            check((mean - want).abs() < 0.02 * want, &format!("{rate} Hz: mean step {mean:.0} µs"));
            check(dts.iter().all(|&d| (d - want).abs() < 0.2 * want), &format!("{rate} Hz: every step within 20 %"));
        }
        check(link.dec.stats.errors() == 0, &format!("no frame lost or corrupted: {:?}", link.dec.stats));

        // Bad input: garbage and a corrupted frame get no answer; bad commands get NACKs.
        link.send_raw(&[0x42, 0x13, 0x00, 0x77, 0x88, 0x99, 0x00]);
        let mut bad = encode(&Message::Command(Command::StopStream), 200);
        bad[3] ^= 0x20;
        link.send_raw(&bad);
        let s = link.command(Command::SetRate { rate_hz: 5 });
        link.expect_nack(s, nack_reason::BAD_ARGUMENT, "set_rate 5 Hz");
        let mut unknown = Vec::new();
        wasm_fusion::protocol::encoder::encode_raw_into(
            PROTOCOL_VERSION,
            msg_type::COMMAND,
            201,
            &[0x55],
            &mut unknown,
        );
        link.send_raw(&unknown);
        link.expect_nack(201, nack_reason::UNKNOWN_COMMAND, "unknown opcode 0x55");
        let mut oversize = vec![0x41u8; 1000];
        oversize.push(0);
        link.send_raw(&oversize);
        let s = link.command(Command::GetStatus);
        match link.answer_to(s, Duration::from_secs(10)) {
            Some(Message::Status(st)) => {
                check(st.rx_errors >= 2, &format!("status counts the dropped frames: rx_errors = {}", st.rx_errors));
                check(st.rate_hz == 50 && st.flags & 1 == 1, "status: 50 Hz, streaming");
            }
            m => fail(&format!("GET_STATUS after the oversize frame: {m:?}")),
        }

        // Calibration round trip.
        let cal = true_calibration([0.0; 3]);
        let s = link.send(Message::CalSet(cal));
        match link.answer_to(s, Duration::from_secs(10)) {
            Some(Message::CalAck(a)) => check(a.crc == cal.crc && a.seq == cal.seq, "CAL_SET → CAL_ACK with its CRC"),
            m => fail(&format!("CAL_SET: {m:?}")),
        }
        let mut broken = cal;
        broken.crc ^= 1;
        let s = link.send(Message::CalSet(broken));
        link.expect_nack(s, nack_reason::BAD_CAL_CRC, "CAL_SET with a wrong coefficient CRC");
        let s = link.send(Message::CalGet);
        match link.answer_to(s, Duration::from_secs(10)) {
            Some(Message::Calibration { block: c, .. }) => {
                check(
                    c.format == CAL_FORMAT
                        && c.acc_x == cal.acc_x
                        && c.mag_mr == cal.mag_mr
                        && c.mag_mr0 == cal.mag_mr0,
                    "CAL_GET returns the set coefficients bit-exact",
                );
                check(c.crc_ok(), "CAL_GET coefficients carry a valid CRC");
            }
            m => fail(&format!("CAL_GET: {m:?}")),
        }

        // Saved, the set survives a reset: the QEMU image's store is a flash model in RAM that
        // QEMU's reset and the start-up code leave alone (firmware/src/app/main.c).
        // Sent at once with it, more than the module's 512-byte receive ring while the save's
        // flash erase stops its main loop: an oversize frame, then GET_STATUS. The USART holds
        // the line (RTS) instead of dropping bytes, so both end where they should: one more
        // damaged frame, and the GET_STATUS answered.
        let asked = link.command(Command::GetStatus);
        let errors_before = match link.answer_to(asked, Duration::from_secs(10)) {
            Some(Message::Status(st)) => st.rx_errors,
            m => fail(&format!("GET_STATUS before the save: {m:?}")),
        };
        let save = link.command(Command::SaveCalibration);
        let save_sent = Instant::now();
        let mut burst = vec![0x41u8; 3000];
        burst.push(0);
        link.send_raw(&burst);
        let status = link.command(Command::GetStatus);
        let what = "save_calibration (the QEMU image's store is RAM)";
        match link.reply_to(save) {
            Message::Ack(_) => println!("ok   {what}: ACK after {} ms of real time", save_sent.elapsed().as_millis()),
            m => fail(&format!("{what}: expected ACK, got {m:?}")),
        }
        match link.answer_to(status, Duration::from_secs(10)) {
            Some(Message::Status(st)) => check(
                st.rx_errors == errors_before + 1,
                &format!(
                    "3 KB during the save's erase: GET_STATUS after it answered, rx_errors {errors_before} → {}",
                    st.rx_errors
                ),
            ),
            m => fail(&format!("GET_STATUS after 3 KB during the save's erase: {m:?}")),
        }
        let s = link.command(Command::Reboot);
        link.expect_ack(s, "reboot");
        std::thread::sleep(Duration::from_millis(1500));
        link.flush();
        let s = link.send(Message::CalGet);
        match link.answer_to(s, Duration::from_secs(10)) {
            Some(Message::Calibration { block: c, .. }) => {
                check(
                    c.acc_x == cal.acc_x && c.mag_mr == cal.mag_mr && c.mag_mr0 == cal.mag_mr0 && c.crc_ok(),
                    "after reboot: the saved calibration is in force",
                );
                check(c.seq >= 1, &format!("after reboot: cal_seq {} (numbered by the store)", c.seq));
            }
            m => fail(&format!("CAL_GET after reboot: {m:?}")),
        }
        let s = link.command(Command::StartStream);
        link.expect_ack(s, "start_stream after reboot");

        // Known motion and injected errors: the on-board orientation against the truth.
        let s = link.command(Command::SetRate { rate_hz: 100 });
        link.expect_ack(s, "set_rate 100");
        link.samples(300);
        let good = still_error_deg(&mut link);
        check(good < 2.0, &format!("calibrated, still: on-board orientation {good:.2}° from the truth"));
        let errors = SimErrorModel { acc_offset: [3300.0, 0.0, 0.0], ..SimErrorModel::ideal() };
        let s = link.command(Command::SimSetErrorModel(errors));
        link.expect_ack(s, "sim_set_error_model (accelerometer x offset ≈ 0.2 g)");
        link.flush();
        let before = link.samples(50);
        let mean_x = before.iter().map(|(_, s)| s.acc[0] as f64).sum::<f64>() / 50.0;
        link.samples(700);
        let bad = still_error_deg(&mut link);
        check(bad > 5.0, &format!("with the injected error: {bad:.2}° from the truth (raw x mean {mean_x:.0} counts)"));
        let fix = true_calibration([-3300.0 * 0.061e-3, 0.0, 0.0]);
        let s = link.send(Message::CalSet(fix));
        match link.answer_to(s, Duration::from_secs(10)) {
            Some(Message::CalAck(_)) => {}
            m => fail(&format!("CAL_SET of the compensating set: {m:?}")),
        }
        link.samples(700);
        let fixed = still_error_deg(&mut link);
        check(fixed < 2.0, &format!("calibration compensating the error: {fixed:.2}° from the truth"));

        poses_and_error_model(&mut link);
        gyroscope_matrix(&mut link, &device_info, &fix);

        let s = link.command(Command::StopStream);
        link.expect_ack(s, "stop_stream");
        check(link.dec.stats.crc_errors == 0 && link.dec.stats.cobs_errors == 0, "no corrupted frame from the device");
        println!("device link check: all passed");
    }
}
