//! One example of every message, with realistic values: used by the tests and by the shared
//! test-vector generator (tests/protocol_vectors.rs).

use crate::protocol::messages::*;

pub fn sample() -> Sample {
    Sample {
        t_us: 12_345_678_901,
        node_id: 2,
        flags: sample_flags::CALIBRATED | sample_flags::SIMULATED,
        acc: [-120, 35, 16_390],
        gyr: [14, -3, 0],
        mag: [1520, -310, -4100],
        temp_cdeg: 2_537,
        quat_wxyz: [0.981_627_2, 0.0, 0.190_809, -0.000_5],
    }
}

pub fn calibration() -> Calibration {
    let mut c = Calibration {
        format: CAL_FORMAT,
        seq: 7,
        flags: cal_flags::GYR_DEADBAND,
        acc_x: [6.1e-5, 2.0e-7, -1.5e-7, 1.0e-7, 6.09e-5, 3.0e-7, -2.0e-7, 1.0e-7, 6.12e-5, 0.012, -0.008, 0.021],
        acc_sigma_g: [0.003, 0.0031, 0.0029],
        gyr_offset: [14.2, -3.1, 0.4],
        gyr_sigma: [2.1, 1.9, 2.4],
        mag_mr: [2.4e-4, 1.0e-6, -2.0e-6, 1.0e-6, 2.5e-4, 3.0e-6, -2.0e-6, 3.0e-6, 2.3e-4],
        mag_mr0: [210.5, -95.0, 402.25],
        gyr_m: IDENTITY_GYR_M,
        crc: 0,
    };
    c.crc = c.computed_crc();
    c
}

/// The example set in format 2: the same, with a gyroscope sensitivity/misalignment matrix
/// (gains +2 %, −1.5 %, +0.5 %; cross-axis terms ≈ 0.5°).
pub fn calibration_format_2() -> Calibration {
    let mut c = calibration();
    c.format = CAL_FORMAT_GYR_MATRIX;
    c.gyr_m = [1.02, 0.0087, -0.0052, -0.0061, 0.985, 0.0079, 0.0044, -0.0093, 1.005];
    c.crc = c.computed_crc();
    c
}

/// The example STATUS as sent once a second while streaming (answering no request).
pub fn status() -> Status {
    Status {
        reply: Reply::NONE,
        t_us: 60_000_000,
        battery_mv: 3_912,
        charging: true,
        power_good: true,
        sd_state: sd_state::LOGGING,
        samples_dropped: 3,
        rx_errors: 1,
        rate_hz: 100,
        node_id: 2,
        flags: status_flags::STREAMING | status_flags::LOGGING,
        log_file: 12,
    }
}

/// The example DEVICE_INFO as in an SD log's header (answering no request).
pub fn device_info() -> DeviceInfo {
    DeviceInfo {
        reply: Reply::NONE,
        fw_version: [0, 2, 0],
        protocol_version: 2,
        serial: [0x33, 0x00, 0x41, 0x00, 0x0d, 0x51, 0x34, 0x38, 0x36, 0x39, 0x33, 0x37],
        node_id: 2,
        hw_flags: 1,
        acc_range_g: 2,
        mag_range_gauss: 2,
        gyr_range_dps: 245,
        acc_mg_per_lsb: 0.061,
        gyr_mdps_per_lsb: 8.75,
        mag_mgauss_per_lsb: 0.08,
        max_rate_hz: 100,
        protocol_revision: 0,
    }
}

/// One example of every message type and command; the answers name the requests they answer
/// (`Reply`), as a device sends them.
pub fn all_messages() -> Vec<Message> {
    use msg_type::{CAL_GET, CAL_SET, COMMAND};
    vec![
        Message::Sample(sample()),
        Message::Status(Status { reply: Reply::to(5, COMMAND, opcode::GET_STATUS), ..status() }),
        Message::DeviceInfo(DeviceInfo { reply: Reply::to(4, COMMAND, opcode::GET_INFO), ..device_info() }),
        Message::LogStart(LogStart {
            log_format: 1,
            file_no: 12,
            t_us: 1_000_000,
            rate_hz: 100,
            session_id: 0x5EC0_0001,
        }),
        Message::Command(Command::StartStream),
        Message::Command(Command::StopStream),
        Message::Command(Command::SetRate { rate_hz: 50 }),
        Message::Command(Command::StartLog),
        Message::Command(Command::StopLog),
        Message::Command(Command::SetNodeId { node_id: 3 }),
        Message::Command(Command::SaveCalibration),
        Message::Command(Command::Reboot),
        Message::Command(Command::GetInfo),
        Message::Command(Command::GetStatus),
        Message::Command(Command::SimSetMotion { profile: sim_motion::SPIN_Z, rate_dps: 45.0 }),
        // "X up" (−90° about y): the accelerometer reads +1 g on x.
        Message::Command(Command::SimSetPose {
            quat_wxyz: [std::f32::consts::FRAC_1_SQRT_2, 0.0, -std::f32::consts::FRAC_1_SQRT_2, 0.0],
        }),
        Message::Command(Command::SimSetErrorModel(SimErrorModel {
            acc_matrix: [1.02, 0.004, -0.003, 0.002, 0.98, 0.005, -0.006, 0.001, 1.01],
            acc_offset: [200.0, -150.0, 80.5],
            gyr_offset: [25.0, -12.0, 7.25],
            mag_matrix: [1.1, 0.05, -0.02, 0.05, 0.9, 0.03, -0.02, 0.03, 1.05],
            mag_offset: [300.0, -200.0, 150.0],
        })),
        Message::Ack(Reply::to(9, COMMAND, opcode::SET_RATE)),
        Message::Nack(Nack { reply: Reply::to(10, COMMAND, opcode::SET_RATE), reason: nack_reason::BAD_ARGUMENT }),
        Message::CalGet,
        Message::CalSet(calibration()),
        Message::Calibration { reply: Reply::to(19, CAL_GET, 0), block: calibration() },
        Message::CalAck(CalAck { reply: Reply::to(20, CAL_SET, 0), seq: 7, crc: calibration().crc }),
        Message::Command(Command::TimeBeacon { host_t_us: 1_765_962_000_123_456 }),
        Message::Command(Command::StartLogSession { session_id: 0x5EC0_0001 }),
        Message::Command(Command::SimSetClockPpm { ppm: 40.0 }),
        Message::TimeSync(TimeSync {
            reply: Reply::to(21, COMMAND, opcode::TIME_BEACON),
            host_t_us: 1_765_962_000_123_456,
            t_us: 61_234_567,
        }),
        Message::Command(Command::SelfTest),
        Message::SelfTestResult(self_test_result()),
        // Gains +3 %, −2 %, +1 %, cross-axis terms ≈ 0.6°.
        Message::Command(Command::SimSetGyrMatrix {
            gyr_matrix: [1.03, 0.01, -0.008, -0.011, 0.98, 0.009, 0.007, -0.01, 1.01],
        }),
    ]
}

/// A self-test answer with every kind of item: passed, failed (the gyroscope's z deflection under
/// its limit, a corrupt calibration slot) and not checked (no battery reading).
pub fn self_test_result() -> SelfTestResult {
    use crate::protocol::messages::self_test::{FAIL, NOT_CHECKED, PASS};
    let v: [(u8, i32); 20] = [
        (PASS, 0xD4),
        (PASS, 0x49),
        (PASS, 352),
        (PASS, 348),
        (PASS, 351),
        (PASS, 90_125),
        (PASS, 89_870),
        (FAIL, 12_250),
        (PASS, 456),
        (PASS, 1),
        (PASS, 7_421),
        (PASS, 512),
        (PASS, 0),
        (PASS, 0x3A7F),
        (PASS, 115_200),
        (NOT_CHECKED, 0),
        (PASS, 2),
        (PASS, 4),
        (FAIL, -1),
        (PASS, 615),
    ];
    let mut items = [SelfTestItem::default(); 20];
    for (item, (result, value)) in items.iter_mut().zip(v) {
        *item = SelfTestItem { result, value };
    }
    SelfTestResult { reply: Reply::to(22, msg_type::COMMAND, opcode::SELF_TEST), items }
}
