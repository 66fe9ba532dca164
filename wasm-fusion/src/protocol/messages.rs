//! The messages of the link protocol and their little-endian payload layouts, in version 2 and
//! in version 1 (read from old SD logs and modules; docs/protocol.md, "Messages" and "Version 1",
//! is the normative description of every field).

use super::crc::crc32;
use super::le::{Reader, Writer};

/// Message type codes (byte 1 of a frame).
pub mod msg_type {
    pub const SAMPLE: u8 = 0x01;
    pub const STATUS: u8 = 0x02;
    pub const DEVICE_INFO: u8 = 0x03;
    pub const LOG_START: u8 = 0x04;
    /// Revision 1: the answer to a `time_beacon`, also written to the SD log.
    pub const TIME_SYNC: u8 = 0x05;
    /// Revision 2: the answer to a `self_test`.
    pub const SELF_TEST_RESULT: u8 = 0x06;
    pub const COMMAND: u8 = 0x10;
    pub const ACK: u8 = 0x11;
    pub const NACK: u8 = 0x12;
    pub const CAL_GET: u8 = 0x20;
    pub const CAL_SET: u8 = 0x21;
    pub const CALIBRATION: u8 = 0x22;
    pub const CAL_ACK: u8 = 0x23;
}

/// Command opcodes (first payload byte of a COMMAND). 0x80 and up are test-only: accepted by
/// the simulated-sensor build only, NACKed with `NOT_SUPPORTED` by the hardware build.
pub mod opcode {
    pub const START_STREAM: u8 = 0x01;
    pub const STOP_STREAM: u8 = 0x02;
    pub const SET_RATE: u8 = 0x03;
    pub const START_LOG: u8 = 0x04;
    pub const STOP_LOG: u8 = 0x05;
    pub const SET_NODE_ID: u8 = 0x06;
    pub const SAVE_CALIBRATION: u8 = 0x07;
    pub const REBOOT: u8 = 0x08;
    pub const GET_INFO: u8 = 0x09;
    pub const GET_STATUS: u8 = 0x0A;
    /// Revision 1: the host's clock, answered by TIME_SYNC (docs/protocol.md, "Time sync").
    pub const TIME_BEACON: u8 = 0x0B;
    /// Revision 1: `start_log` with a session id written into LOG_START.
    pub const START_LOG_SESSION: u8 = 0x0C;
    /// Revision 2: check the module's parts, answered by SELF_TEST_RESULT.
    pub const SELF_TEST: u8 = 0x0D;
    pub const SIM_SET_MOTION: u8 = 0x80;
    // 0x81 retired (sim_set_errors, per-axis gain + offset): superseded by SIM_SET_ERROR_MODEL.
    pub const SIM_SET_POSE: u8 = 0x82;
    pub const SIM_SET_ERROR_MODEL: u8 = 0x83;
    /// Revision 1: run the module's time base this many ppm fast (negative: slow).
    pub const SIM_SET_CLOCK_PPM: u8 = 0x84;
    /// Test-only: the simulated gyroscope's sensitivity/misalignment (calibration format 2's G
    /// undoes it).
    pub const SIM_SET_GYR_MATRIX: u8 = 0x85;
}

/// The additions to version 2 this crate reads and a device of this edition reports in
/// DEVICE_INFO `protocol_revision`: 1 = time sync (TIME_BEACON, TIME_SYNC), sessions
/// (START_LOG_SESSION, LOG_START `session_id`) and the test-only clock rate; 2 = the self-test
/// (SELF_TEST, SELF_TEST_RESULT).
pub const PROTOCOL_REVISION: u8 = 2;

/// Reasons carried by a NACK.
pub mod nack_reason {
    pub const UNKNOWN_TYPE: u8 = 1;
    pub const UNKNOWN_COMMAND: u8 = 2;
    pub const BAD_LENGTH: u8 = 3;
    pub const BAD_ARGUMENT: u8 = 4;
    pub const BAD_VERSION: u8 = 5;
    pub const BAD_CAL_CRC: u8 = 6;
    pub const NOT_SUPPORTED: u8 = 7;
    pub const BUSY: u8 = 8;
    pub const FLASH_ERROR: u8 = 9;
    pub const SD_ERROR: u8 = 10;
    pub const NAMES: [&str; 11] = [
        "none",
        "unknown_type",
        "unknown_command",
        "bad_length",
        "bad_argument",
        "bad_version",
        "bad_cal_crc",
        "not_supported",
        "busy",
        "flash_error",
        "sd_error",
    ];
}

/// Bits of [`Sample::flags`].
pub mod sample_flags {
    /// The set in force converts the accelerometer or the magnetometer: its part of either is not
    /// the identity ([`super::Calibration::converts_acc`], [`super::Calibration::converts_mag`]).
    /// (Version 1: "a set was loaded", from flash or CAL_SET, whatever it held.)
    pub const CALIBRATED: u16 = 1 << 0;
    /// The module moved during the start-up gyroscope measurement: the stored offset is used.
    pub const GYR_OFFSET_STORED: u16 = 1 << 1;
    /// The sensor read failed, or a sensor had no new conversion: values repeat earlier ones.
    pub const SENSOR_FAULT: u16 = 1 << 2;
    /// A raw value is at the end of its range (clipped).
    pub const CLIPPED: u16 = 1 << 3;
    /// The values come from the simulated sensor.
    pub const SIMULATED: u16 = 1 << 4;
    /// This sample is also being written to the SD log.
    pub const LOGGING: u16 = 1 << 5;
}

/// Bits of [`Status::flags`].
pub mod status_flags {
    pub const STREAMING: u16 = 1 << 0;
    pub const LOGGING: u16 = 1 << 1;
    pub const GYR_OFFSET_STORED: u16 = 1 << 2;
    /// The set in force converts neither the accelerometer nor the magnetometer (both parts are
    /// the identity): the complement of [`super::sample_flags::CALIBRATED`]. (Version 1: no set
    /// was loaded since boot, from flash or CAL_SET.)
    pub const CAL_DEFAULT: u16 = 1 << 3;
    pub const SIMULATED: u16 = 1 << 4;
    pub const SENSOR_FAULT: u16 = 1 << 5;
    /// This run began with a watchdog reset (hardware image).
    pub const WATCHDOG_RESET: u16 = 1 << 6;
    /// This run began with a brown-out reset (hardware image).
    pub const BROWNOUT_RESET: u16 = 1 << 7;
    /// VDD under 2.9 V: no flash or SD writes (hardware image).
    pub const LOW_SUPPLY: u16 = 1 << 8;
    /// The crystal failed: running on the internal oscillator (hardware image).
    pub const CLOCK_FAULT: u16 = 1 << 9;
    /// The set in force came from a CAL_SET that has not been saved (`save_calibration`) since.
    pub const CAL_UNSAVED: u16 = 1 << 10;
}

/// SD card states in [`Status::sd_state`].
pub mod sd_state {
    pub const ABSENT: u8 = 0;
    pub const IDLE: u8 = 1;
    pub const LOGGING: u8 = 2;
    pub const ERROR: u8 = 3;
    pub const FULL: u8 = 4;
    pub const NAMES: [&str; 5] = ["absent", "idle", "logging", "error", "full"];
}

/// Which request a message answers: the request frame's `seq` and type, and for a COMMAND its
/// opcode (0 for other types). Messages nobody asked for (a STATUS once a second, the SD log's
/// header) carry [`Reply::NONE`]: no message type is 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Reply {
    pub req_seq: u8,
    pub req_type: u8,
    pub opcode: u8,
}

impl Reply {
    pub const NONE: Reply = Reply { req_seq: 0, req_type: 0, opcode: 0 };
    /// The reply to a request frame.
    pub fn to(req_seq: u8, req_type: u8, opcode: u8) -> Self {
        Self { req_seq, req_type, opcode }
    }
    /// Does it answer a request?
    pub fn is_answer(&self) -> bool {
        self.req_type != 0
    }
}

/// One sensor sample with the on-board orientation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Device time of the sensor read, µs since boot.
    pub t_us: u64,
    pub node_id: u8,
    pub flags: u16,
    /// Raw counts, sensor axes.
    pub acc: [i16; 3],
    pub gyr: [i16; 3],
    pub mag: [i16; 3],
    /// Sensor temperature, 0.01 °C.
    pub temp_cdeg: i16,
    /// On-board Madgwick orientation, sensor-to-NWU, `[w, x, y, z]`.
    pub quat_wxyz: [f32; 4],
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Status {
    /// The GET_STATUS it answers, or [`Reply::NONE`] (once a second while streaming, in logs).
    pub reply: Reply,
    pub t_us: u64,
    pub battery_mv: u16,
    /// BQ24072 CHG pin: charging.
    pub charging: bool,
    /// BQ24072 PGOOD pin: valid input power.
    pub power_good: bool,
    pub sd_state: u8,
    /// Samples not sent or not logged because a buffer was full, since boot.
    pub samples_dropped: u32,
    /// Received blocks dropped without an answer (COBS, too short, CRC, oversize), since boot.
    pub rx_errors: u32,
    pub rate_hz: u8,
    pub node_id: u8,
    pub flags: u16,
    /// Number of the log file being written (LOGnnnnn.BIN), 0 = none.
    pub log_file: u16,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeviceInfo {
    /// The GET_INFO it answers, or [`Reply::NONE`] (the SD log's header).
    pub reply: Reply,
    pub fw_version: [u8; 3],
    pub protocol_version: u8,
    /// The STM32 96-bit unique id.
    pub serial: [u8; 12],
    pub node_id: u8,
    /// Bit 0: simulated sensor build.
    pub hw_flags: u8,
    pub acc_range_g: u8,
    pub mag_range_gauss: u8,
    pub gyr_range_dps: u16,
    pub acc_mg_per_lsb: f32,
    pub gyr_mdps_per_lsb: f32,
    pub mag_mgauss_per_lsb: f32,
    pub max_rate_hz: u8,
    /// Additions within the protocol version the device knows (docs/protocol.md, "Extending the
    /// protocol"); 0 in version 1 frames, which do not carry it.
    pub protocol_revision: u8,
}

/// First frame of an SD log file, followed by DEVICE_INFO and CALIBRATION (the file header).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogStart {
    pub log_format: u8,
    pub file_no: u16,
    pub t_us: u64,
    pub rate_hz: u8,
    /// Revision 1: the session this file belongs to (`start_log_session`); 0 = none (a plain
    /// `start_log`, or a file written before revision 1, whose LOG_START is 12 bytes long).
    pub session_id: u32,
}

/// Bytes of LOG_START without `session_id` (version 1, version 2 revision 0).
pub const LOG_START_BASE_LEN: usize = 12;

/// The answer to a `time_beacon`: the host's clock as the beacon carried it and the module's
/// clock when it handled the beacon. Also written to the SD log while logging, so a file maps
/// onto the host's time base without the link (docs/protocol.md, "Time sync").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeSync {
    pub reply: Reply,
    /// The beacon's `host_t_us`, as sent.
    pub host_t_us: u64,
    /// Device time when the beacon was handled, µs since boot (the time base of SAMPLE `t_us`).
    pub t_us: u64,
}

/// The self-test's items (docs/protocol.md, "Self-test"): each a result and a measured value
/// (i32, in the unit its name ends with), in wire order. Later items are only ever appended.
pub mod self_test {
    pub const NOT_CHECKED: u8 = 0;
    pub const PASS: u8 = 1;
    pub const FAIL: u8 = 2;
    pub const ITEMS: [&str; 20] = [
        "g_who_am_i",
        "xm_who_am_i",
        "acc_st_x_mg",
        "acc_st_y_mg",
        "acc_st_z_mg",
        "gyr_st_x_mdps",
        "gyr_st_y_mdps",
        "gyr_st_z_mdps",
        "mag_field_mgauss",
        "sd_state",
        "sd_free_mib",
        "sd_write_read_bytes",
        "rn41_config",
        "rn41_name",
        "rn41_baud",
        "battery_mv",
        "charger_pins",
        "cal_slot_0_seq",
        "cal_slot_1_seq",
        "rn41_version_x100",
    ];
    /// Items of revision 2 as first released (before `rn41_version_x100`): the shortest answer; the
    /// items after them read as not checked when absent.
    pub const ITEMS_FIRST_RELEASE: usize = 19;
    /// Bytes per item: result u8, value i32.
    pub const ITEM_LEN: usize = 5;
}

/// One self-test item: [`self_test`] `NOT_CHECKED`, `PASS` or `FAIL`, and what was measured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SelfTestItem {
    pub result: u8,
    pub value: i32,
}

/// The answer to `self_test`: the items of [`self_test::ITEMS`], in their order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SelfTestResult {
    pub reply: Reply,
    pub items: [SelfTestItem; self_test::ITEMS.len()],
}

/// Calibration format of [`Calibration::format`]: 1, the first model (144-byte block).
pub const CAL_FORMAT: u16 = 1;
/// Format 2: format 1 plus the gyroscope sensitivity/misalignment matrix (180-byte block).
pub const CAL_FORMAT_GYR_MATRIX: u16 = 2;

/// Bits of [`Calibration::flags`]: the paper's dead bands (components below 3σ set to 0).
pub mod cal_flags {
    pub const ACC_DEADBAND: u16 = 1 << 0;
    pub const GYR_DEADBAND: u16 = 1 << 1;
}

/// Calibration coefficients, applied to raw counts (docs/protocol.md, "Calibration"; the model
/// of wasm-fusion's `calibration` module): accelerometer `[x y z 1]·X` (g), gyroscope
/// `G·(raw − offset)` (counts; G the identity in format 1), magnetometer `MR·(raw − MR0)` (unit
/// field); optional dead bands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    pub format: u16,
    /// Sequence number, incremented by the device on every flash save.
    pub seq: u32,
    /// [`cal_flags`].
    pub flags: u16,
    /// X, 4×3, row-major (`acc_x[r * 3 + c]`): rows multiply x, y, z, 1.
    pub acc_x: [f32; 12],
    /// Accelerometer noise σ per axis, g (for the dead band).
    pub acc_sigma_g: [f32; 3],
    /// Gyroscope offset and standard deviation, counts.
    pub gyr_offset: [f32; 3],
    pub gyr_sigma: [f32; 3],
    /// MR, 3×3, row-major.
    pub mag_mr: [f32; 9],
    /// MR0, counts.
    pub mag_mr0: [f32; 3],
    /// G, the gyroscope's sensitivity and misalignment, 3×3 row-major, unit-free (format 2; a
    /// format-1 block has none on the wire and reads as the identity).
    pub gyr_m: [f32; 9],
    /// CRC-32 of the bytes before it in the payload.
    pub crc: u32,
}

/// The accelerometer part of the identity set (X = [I; 0]).
pub const IDENTITY_ACC_X: [f32; 12] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
/// The magnetometer parts of the identity set (MR = I, MR0 = 0).
pub const IDENTITY_MAG_MR: [f32; 9] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
pub const IDENTITY_MAG_MR0: [f32; 3] = [0.0; 3];
/// The gyroscope matrix of a format-1 block (and of the identity set).
pub const IDENTITY_GYR_M: [f32; 9] = IDENTITY_MAG_MR;

impl Calibration {
    /// The identity calibration with a valid CRC.
    pub fn identity() -> Self {
        let mut c = Self {
            format: CAL_FORMAT,
            seq: 0,
            flags: cal_flags::GYR_DEADBAND,
            acc_x: IDENTITY_ACC_X,
            acc_sigma_g: [0.0; 3],
            gyr_offset: [0.0; 3],
            gyr_sigma: [0.0; 3],
            mag_mr: IDENTITY_MAG_MR,
            mag_mr0: IDENTITY_MAG_MR0,
            gyr_m: IDENTITY_GYR_M,
            crc: 0,
        };
        c.crc = c.computed_crc();
        c
    }
    /// Bytes of this block on the wire: [`CALIBRATION_FORMAT_2_LEN`] for format 2,
    /// [`CALIBRATION_LEN`] for format 1 (and for a format this crate does not know, which is
    /// read with format 1's layout and never applied).
    pub fn wire_len(&self) -> usize {
        block_len(self.format)
    }
    fn write_coefficients(&self, w: &mut Writer) {
        w.u16(self.format)
            .u32(self.seq)
            .u16(self.flags)
            .f32s(&self.acc_x)
            .f32s(&self.acc_sigma_g)
            .f32s(&self.gyr_offset)
            .f32s(&self.gyr_sigma)
            .f32s(&self.mag_mr)
            .f32s(&self.mag_mr0);
        if self.format == CAL_FORMAT_GYR_MATRIX {
            w.f32s(&self.gyr_m);
        }
    }
    /// The CRC the coefficients should carry.
    pub fn computed_crc(&self) -> u32 {
        let mut w = Writer::default();
        self.write_coefficients(&mut w);
        crc32(&w.buf)
    }
    pub fn crc_ok(&self) -> bool {
        self.crc == self.computed_crc()
    }
    /// A block a host may apply: a format this crate knows (1 or 2), with its CRC right.
    pub fn usable(&self) -> bool {
        matches!(self.format, CAL_FORMAT | CAL_FORMAT_GYR_MATRIX) && self.crc_ok()
    }
    /// The accelerometer part converts counts to g: `acc_x` is not exactly the identity's.
    /// (An identity part leaves counts; a host then uses DEVICE_INFO's nominal scale.)
    pub fn converts_acc(&self) -> bool {
        self.acc_x != IDENTITY_ACC_X
    }
    /// The magnetometer part maps counts onto the unit sphere: `mag_mr` or `mag_mr0` is not
    /// exactly the identity's.
    pub fn converts_mag(&self) -> bool {
        self.mag_mr != IDENTITY_MAG_MR || self.mag_mr0 != IDENTITY_MAG_MR0
    }
}

/// Size of a format-1 calibration block on the wire (and in flash).
pub const CALIBRATION_LEN: usize = 144;
/// Size of a format-2 block: format 1's fields, then `gyr_m` (36 bytes), then the CRC.
pub const CALIBRATION_FORMAT_2_LEN: usize = CALIBRATION_LEN + 36;

/// Wire length of a block of this format (format 1's for any format but 2).
pub fn block_len(format: u16) -> usize {
    if format == CAL_FORMAT_GYR_MATRIX {
        CALIBRATION_FORMAT_2_LEN
    } else {
        CALIBRATION_LEN
    }
}

/// Errors injected into the simulated sensor (test-only command): raw = M · ideal + offset,
/// in counts, M row-major. The identity model is the ideal sensor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimErrorModel {
    /// Accelerometer gains, misalignment and cross-axis terms.
    pub acc_matrix: [f32; 9],
    pub acc_offset: [f32; 3],
    pub gyr_offset: [f32; 3],
    /// Magnetometer soft iron.
    pub mag_matrix: [f32; 9],
    /// Magnetometer hard iron.
    pub mag_offset: [f32; 3],
}

impl SimErrorModel {
    pub const IDENTITY: [f32; 9] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    /// The ideal sensor.
    pub fn ideal() -> Self {
        Self {
            acc_matrix: Self::IDENTITY,
            acc_offset: [0.0; 3],
            gyr_offset: [0.0; 3],
            mag_matrix: Self::IDENTITY,
            mag_offset: [0.0; 3],
        }
    }
}

/// Simulated motion profiles. Each starts from the pose set by [`Command::SimSetPose`] (or the
/// simulator's default base orientation).
pub mod sim_motion {
    pub const STILL: u8 = 0;
    /// Constant rate about the sensor z axis.
    pub const SPIN_Z: u8 = 1;
    /// Sinusoidal rocking about x, amplitude = rate / (2π · 0.5 Hz).
    pub const ROCK_X: u8 = 2;
    /// Spin at the rate about a body axis that turns over slowly: the field direction in sensor
    /// axes spirals over the whole sphere in 10 spin turns (3600 / rate s).
    pub const TUMBLE: u8 = 3;
    /// Turns: each later [`Command::SimSetPose`] turns the module from where it is to the new
    /// pose about a fixed body axis, the rate rising and falling as |rate| · sin²(π t / T),
    /// T = 2θ / |rate|; then it holds the pose.
    pub const TURN: u8 = 4;
    /// A knock: acceleration along sensor x of `rate_dps` read as the peak in g (|peak| ≤ 16),
    /// rising and falling as sin²(π t / 30 ms), no rotation; then it holds the pose.
    pub const TAP: u8 = 5;
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Command {
    StartStream,
    StopStream,
    SetRate {
        rate_hz: u8,
    },
    StartLog,
    StopLog,
    SetNodeId {
        node_id: u8,
    },
    SaveCalibration,
    Reboot,
    GetInfo,
    GetStatus,
    SimSetMotion {
        profile: u8,
        rate_dps: f32,
    },
    /// Hold still in this orientation (sensor-to-NWU, unit quaternion w x y z).
    SimSetPose {
        quat_wxyz: [f32; 4],
    },
    SimSetErrorModel(SimErrorModel),
    /// The host's clock, µs on any time base the host keeps (the app: `performance.timeOrigin
    /// + performance.now()`).
    TimeBeacon {
        host_t_us: u64,
    },
    /// `start_log`, with this session id in the new file's LOG_START.
    StartLogSession {
        session_id: u32,
    },
    /// Test-only: the module's clock runs `ppm` parts per million fast (|ppm| ≤ 1000).
    SimSetClockPpm {
        ppm: f32,
    },
    /// Revision 2: check the module's parts (answered by [`Message::SelfTestResult`]).
    SelfTest,
    /// Test-only: the simulated gyroscope reads `gyr_matrix · ideal + gyr_offset` (row-major;
    /// the identity after boot).
    SimSetGyrMatrix {
        gyr_matrix: [f32; 9],
    },
}

impl Command {
    pub fn opcode(&self) -> u8 {
        use opcode::*;
        match self {
            Command::StartStream => START_STREAM,
            Command::StopStream => STOP_STREAM,
            Command::SetRate { .. } => SET_RATE,
            Command::StartLog => START_LOG,
            Command::StopLog => STOP_LOG,
            Command::SetNodeId { .. } => SET_NODE_ID,
            Command::SaveCalibration => SAVE_CALIBRATION,
            Command::Reboot => REBOOT,
            Command::GetInfo => GET_INFO,
            Command::GetStatus => GET_STATUS,
            Command::SimSetMotion { .. } => SIM_SET_MOTION,
            Command::SimSetPose { .. } => SIM_SET_POSE,
            Command::SimSetErrorModel(_) => SIM_SET_ERROR_MODEL,
            Command::TimeBeacon { .. } => TIME_BEACON,
            Command::StartLogSession { .. } => START_LOG_SESSION,
            Command::SimSetClockPpm { .. } => SIM_SET_CLOCK_PPM,
            Command::SelfTest => SELF_TEST,
            Command::SimSetGyrMatrix { .. } => SIM_SET_GYR_MATRIX,
        }
    }
    /// Length of the arguments after the opcode, or `None` for an unknown opcode.
    pub fn args_len(opcode: u8) -> Option<usize> {
        use opcode::*;
        Some(match opcode {
            START_STREAM | STOP_STREAM | START_LOG | STOP_LOG | SAVE_CALIBRATION | REBOOT | GET_INFO | GET_STATUS
            | SELF_TEST => 0,
            SET_RATE | SET_NODE_ID => 1,
            SIM_SET_MOTION => 5,
            SIM_SET_POSE => 16,
            SIM_SET_ERROR_MODEL => 108,
            TIME_BEACON => 8,
            START_LOG_SESSION | SIM_SET_CLOCK_PPM => 4,
            SIM_SET_GYR_MATRIX => 36,
            _ => return None,
        })
    }
}

/// Range of [`Command::SetRate`].
pub const RATE_MIN_HZ: u8 = 10;
pub const RATE_MAX_HZ: u8 = 100;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nack {
    pub reply: Reply,
    /// [`nack_reason`].
    pub reason: u8,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalAck {
    pub reply: Reply,
    /// `cal_seq` and CRC of the set now in force.
    pub seq: u32,
    pub crc: u32,
}

/// Every message of the protocol.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Message {
    Sample(Sample),
    Status(Status),
    DeviceInfo(DeviceInfo),
    LogStart(LogStart),
    Command(Command),
    Ack(Reply),
    Nack(Nack),
    CalGet,
    CalSet(Calibration),
    /// The set in force: the answer to CAL_GET, or (with [`Reply::NONE`]) an SD log's header.
    Calibration {
        reply: Reply,
        block: Calibration,
    },
    CalAck(CalAck),
    TimeSync(TimeSync),
    SelfTestResult(SelfTestResult),
}

/// Why a frame's payload could not be turned into a message (each maps to a NACK reason).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PayloadError {
    UnknownType,
    UnknownCommand,
    BadLength,
}

impl PayloadError {
    pub fn nack_reason(self) -> u8 {
        match self {
            PayloadError::UnknownType => nack_reason::UNKNOWN_TYPE,
            PayloadError::UnknownCommand => nack_reason::UNKNOWN_COMMAND,
            PayloadError::BadLength => nack_reason::BAD_LENGTH,
        }
    }
}

/// Bytes of the [`Reply`] that starts the payload of every answer.
pub const REPLY_LEN: usize = 3;

/// The types a host sends to a device; every other known type goes from device to host (or into
/// a log). A device→host payload may be longer than its layout (fields a later revision appended,
/// ignored); a host→device payload has exactly its layout's length.
pub fn to_device(msg_type: u8) -> bool {
    matches!(msg_type, msg_type::COMMAND | msg_type::CAL_GET | msg_type::CAL_SET)
}

/// Does the payload start with a [`Reply`] in this protocol version? ACK and NACK have always
/// been one; STATUS, DEVICE_INFO, CALIBRATION and CAL_ACK carry one from version 2 on.
pub fn has_reply(version: u8, msg_type: u8) -> bool {
    use msg_type::*;
    match msg_type {
        ACK | NACK => true,
        STATUS | DEVICE_INFO | CALIBRATION | CAL_ACK | TIME_SYNC | SELF_TEST_RESULT => version >= 2,
        _ => false,
    }
}

/// Layout length of each type in a protocol version (1 or 2): the exact length of a host→device
/// payload, the least length of a device→host one. `None` for COMMAND (1 + its arguments) and
/// unknown types.
pub fn payload_len(version: u8, msg_type: u8) -> Option<usize> {
    use msg_type::*;
    let reply = if has_reply(version, msg_type) { REPLY_LEN } else { 0 };
    let v2 = usize::from(version >= 2);
    Some(match msg_type {
        SAMPLE => 47,
        STATUS => reply + 26,
        DEVICE_INFO => reply + 35 + v2,  // + protocol_revision
        LOG_START => LOG_START_BASE_LEN, // + session_id (revision 1), read when present
        TIME_SYNC if version >= 2 => REPLY_LEN + 16,
        // + the later items, read when present
        SELF_TEST_RESULT if version >= 2 => REPLY_LEN + self_test::ITEMS_FIRST_RELEASE * self_test::ITEM_LEN,
        ACK => REPLY_LEN,
        NACK => REPLY_LEN + 1,
        CAL_GET => 0,
        CAL_SET => CALIBRATION_LEN,
        CALIBRATION => reply + CALIBRATION_LEN,
        CAL_ACK => reply + 8,
        _ => return None,
    })
}

fn write_reply(w: &mut Writer, version: u8, msg_type: u8, r: &Reply) {
    if has_reply(version, msg_type) {
        w.u8(r.req_seq).u8(r.req_type).u8(r.opcode);
    }
}

fn read_reply(r: &mut Reader, version: u8, msg_type: u8) -> Reply {
    if has_reply(version, msg_type) {
        Reply { req_seq: r.u8(), req_type: r.u8(), opcode: r.u8() }
    } else {
        Reply::NONE
    }
}

/// Read a block laid out by its format (the caller checked the length with [`block_len`]).
fn read_calibration(r: &mut Reader) -> Calibration {
    let format = r.u16();
    Calibration {
        format,
        seq: r.u32(),
        flags: r.u16(),
        acc_x: r.f32s(),
        acc_sigma_g: r.f32s(),
        gyr_offset: r.f32s(),
        gyr_sigma: r.f32s(),
        mag_mr: r.f32s(),
        mag_mr0: r.f32s(),
        gyr_m: if format == CAL_FORMAT_GYR_MATRIX { r.f32s() } else { IDENTITY_GYR_M },
        crc: r.u32(),
    }
}

/// The format field of a block starting at `payload[at..]` (0 when too short to hold one).
fn block_format(payload: &[u8], at: usize) -> u16 {
    payload.get(at..at + 2).map_or(0, |b| u16::from_le_bytes([b[0], b[1]]))
}

impl Message {
    pub fn msg_type(&self) -> u8 {
        use msg_type::*;
        match self {
            Message::Sample(_) => SAMPLE,
            Message::Status(_) => STATUS,
            Message::DeviceInfo(_) => DEVICE_INFO,
            Message::LogStart(_) => LOG_START,
            Message::Command(_) => COMMAND,
            Message::Ack(_) => ACK,
            Message::Nack(_) => NACK,
            Message::CalGet => CAL_GET,
            Message::CalSet(_) => CAL_SET,
            Message::Calibration { .. } => CALIBRATION,
            Message::CalAck(_) => CAL_ACK,
            Message::TimeSync(_) => TIME_SYNC,
            Message::SelfTestResult(_) => SELF_TEST_RESULT,
        }
    }

    /// The request this message answers ([`Reply::NONE`] for messages that answer none).
    pub fn reply(&self) -> Reply {
        match self {
            Message::Status(s) => s.reply,
            Message::DeviceInfo(i) => i.reply,
            Message::Ack(r) => *r,
            Message::Nack(n) => n.reply,
            Message::Calibration { reply, .. } => *reply,
            Message::CalAck(a) => a.reply,
            Message::TimeSync(t) => t.reply,
            Message::SelfTestResult(t) => t.reply,
            _ => Reply::NONE,
        }
    }

    /// The payload bytes (after the frame header) in a protocol version: 2, or 1 (no [`Reply`]
    /// before STATUS, DEVICE_INFO, CALIBRATION and CAL_ACK, no `protocol_revision`).
    pub fn write_payload(&self, version: u8, w: &mut Writer) {
        let t = self.msg_type();
        write_reply(w, version, t, &self.reply());
        match self {
            Message::Sample(s) => {
                w.u64(s.t_us)
                    .u8(s.node_id)
                    .u16(s.flags)
                    .i16s(&s.acc)
                    .i16s(&s.gyr)
                    .i16s(&s.mag)
                    .i16(s.temp_cdeg)
                    .f32s(&s.quat_wxyz);
            }
            Message::Status(s) => {
                let power = u8::from(s.charging) | u8::from(s.power_good) << 1;
                w.u64(s.t_us)
                    .u16(s.battery_mv)
                    .u8(power)
                    .u8(s.sd_state)
                    .u32(s.samples_dropped)
                    .u32(s.rx_errors)
                    .u8(s.rate_hz)
                    .u8(s.node_id)
                    .u16(s.flags)
                    .u16(s.log_file);
            }
            Message::DeviceInfo(d) => {
                w.bytes(&d.fw_version)
                    .u8(d.protocol_version)
                    .bytes(&d.serial)
                    .u8(d.node_id)
                    .u8(d.hw_flags)
                    .u8(d.acc_range_g)
                    .u8(d.mag_range_gauss);
                w.u16(d.gyr_range_dps)
                    .f32(d.acc_mg_per_lsb)
                    .f32(d.gyr_mdps_per_lsb)
                    .f32(d.mag_mgauss_per_lsb)
                    .u8(d.max_rate_hz);
                if version >= 2 {
                    w.u8(d.protocol_revision);
                }
            }
            Message::LogStart(l) => {
                w.u8(l.log_format).u16(l.file_no).u64(l.t_us).u8(l.rate_hz);
                if version >= 2 {
                    w.u32(l.session_id);
                }
            }
            Message::Command(c) => {
                w.u8(c.opcode());
                match c {
                    Command::SetRate { rate_hz } => {
                        w.u8(*rate_hz);
                    }
                    Command::SetNodeId { node_id } => {
                        w.u8(*node_id);
                    }
                    Command::SimSetMotion { profile, rate_dps } => {
                        w.u8(*profile).f32(*rate_dps);
                    }
                    Command::SimSetPose { quat_wxyz } => {
                        w.f32s(quat_wxyz);
                    }
                    Command::SimSetErrorModel(e) => {
                        w.f32s(&e.acc_matrix)
                            .f32s(&e.acc_offset)
                            .f32s(&e.gyr_offset)
                            .f32s(&e.mag_matrix)
                            .f32s(&e.mag_offset);
                    }
                    Command::TimeBeacon { host_t_us } => {
                        w.u64(*host_t_us);
                    }
                    Command::StartLogSession { session_id } => {
                        w.u32(*session_id);
                    }
                    Command::SimSetClockPpm { ppm } => {
                        w.f32(*ppm);
                    }
                    Command::SimSetGyrMatrix { gyr_matrix } => {
                        w.f32s(gyr_matrix);
                    }
                    _ => {}
                }
            }
            Message::Ack(_) => {}
            Message::Nack(n) => {
                w.u8(n.reason);
            }
            Message::CalGet => {}
            Message::CalSet(c) | Message::Calibration { block: c, .. } => {
                c.write_coefficients(w);
                w.u32(c.crc);
            }
            Message::CalAck(a) => {
                w.u32(a.seq).u32(a.crc);
            }
            Message::TimeSync(t) => {
                w.u64(t.host_t_us).u64(t.t_us);
            }
            Message::SelfTestResult(t) => {
                for item in &t.items {
                    w.u8(item.result).u32(item.value as u32);
                }
            }
        }
    }

    /// Parse a payload of the given type in a protocol version (1 or 2). A device→host payload
    /// longer than its layout is read and the rest ignored (fields of a later revision); a
    /// host→device payload must have its exact length. The calibration CRC is *not* checked
    /// here (a wrong one is a valid message that the receiver NACKs or flags).
    pub fn read_payload(version: u8, msg_type: u8, payload: &[u8]) -> Result<Message, PayloadError> {
        use msg_type::*;
        // A block's length follows its format (its first field): CAL_SET is exactly a block of its
        // format's length, CALIBRATION at least the reply fields and that.
        let block_at = if has_reply(version, msg_type) { REPLY_LEN } else { 0 };
        let expected = match msg_type {
            CAL_SET | CALIBRATION => Some(block_at + block_len(block_format(payload, block_at))),
            _ => payload_len(version, msg_type),
        };
        match expected {
            Some(n) if payload.len() < n || (to_device(msg_type) && payload.len() != n) => {
                return Err(PayloadError::BadLength)
            }
            None if msg_type != COMMAND => return Err(PayloadError::UnknownType),
            _ => {}
        }
        let mut r = Reader::new(payload);
        let reply = read_reply(&mut r, version, msg_type);
        let m = match msg_type {
            SAMPLE => Message::Sample(Sample {
                t_us: r.u64(),
                node_id: r.u8(),
                flags: r.u16(),
                acc: r.i16x3(),
                gyr: r.i16x3(),
                mag: r.i16x3(),
                temp_cdeg: r.i16(),
                quat_wxyz: r.f32s(),
            }),
            STATUS => {
                let (t_us, battery_mv, power, sd_state) = (r.u64(), r.u16(), r.u8(), r.u8());
                Message::Status(Status {
                    reply,
                    t_us,
                    battery_mv,
                    charging: power & 1 != 0,
                    power_good: power & 2 != 0,
                    sd_state,
                    samples_dropped: r.u32(),
                    rx_errors: r.u32(),
                    rate_hz: r.u8(),
                    node_id: r.u8(),
                    flags: r.u16(),
                    log_file: r.u16(),
                })
            }
            DEVICE_INFO => Message::DeviceInfo(DeviceInfo {
                reply,
                fw_version: r.array(),
                protocol_version: r.u8(),
                serial: r.array(),
                node_id: r.u8(),
                hw_flags: r.u8(),
                acc_range_g: r.u8(),
                mag_range_gauss: r.u8(),
                gyr_range_dps: r.u16(),
                acc_mg_per_lsb: r.f32(),
                gyr_mdps_per_lsb: r.f32(),
                mag_mgauss_per_lsb: r.f32(),
                max_rate_hz: r.u8(),
                protocol_revision: if version >= 2 { r.u8() } else { 0 },
            }),
            LOG_START => {
                let (log_format, file_no, t_us, rate_hz) = (r.u8(), r.u16(), r.u64(), r.u8());
                let session_id = if r.remaining() >= 4 { r.u32() } else { 0 };
                Message::LogStart(LogStart { log_format, file_no, t_us, rate_hz, session_id })
            }
            COMMAND => {
                if payload.is_empty() {
                    return Err(PayloadError::BadLength);
                }
                let op = r.u8();
                let n = Command::args_len(op).ok_or(PayloadError::UnknownCommand)?;
                if r.remaining() != n {
                    return Err(PayloadError::BadLength);
                }
                use opcode::*;
                Message::Command(match op {
                    START_STREAM => Command::StartStream,
                    STOP_STREAM => Command::StopStream,
                    SET_RATE => Command::SetRate { rate_hz: r.u8() },
                    START_LOG => Command::StartLog,
                    STOP_LOG => Command::StopLog,
                    SET_NODE_ID => Command::SetNodeId { node_id: r.u8() },
                    SAVE_CALIBRATION => Command::SaveCalibration,
                    REBOOT => Command::Reboot,
                    GET_INFO => Command::GetInfo,
                    GET_STATUS => Command::GetStatus,
                    SIM_SET_MOTION => Command::SimSetMotion { profile: r.u8(), rate_dps: r.f32() },
                    SIM_SET_POSE => Command::SimSetPose { quat_wxyz: r.f32s() },
                    SIM_SET_ERROR_MODEL => Command::SimSetErrorModel(SimErrorModel {
                        acc_matrix: r.f32s(),
                        acc_offset: r.f32s(),
                        gyr_offset: r.f32s(),
                        mag_matrix: r.f32s(),
                        mag_offset: r.f32s(),
                    }),
                    TIME_BEACON => Command::TimeBeacon { host_t_us: r.u64() },
                    START_LOG_SESSION => Command::StartLogSession { session_id: r.u32() },
                    SIM_SET_CLOCK_PPM => Command::SimSetClockPpm { ppm: r.f32() },
                    SIM_SET_GYR_MATRIX => Command::SimSetGyrMatrix { gyr_matrix: r.f32s() },
                    SELF_TEST => Command::SelfTest,
                    _ => return Err(PayloadError::UnknownCommand),
                })
            }
            ACK => Message::Ack(reply),
            NACK => Message::Nack(Nack { reply, reason: r.u8() }),
            CAL_GET => Message::CalGet,
            CAL_SET => Message::CalSet(read_calibration(&mut r)),
            CALIBRATION => Message::Calibration { reply, block: read_calibration(&mut r) },
            CAL_ACK => Message::CalAck(CalAck { reply, seq: r.u32(), crc: r.u32() }),
            TIME_SYNC => Message::TimeSync(TimeSync { reply, host_t_us: r.u64(), t_us: r.u64() }),
            SELF_TEST_RESULT => {
                let mut items = [SelfTestItem::default(); self_test::ITEMS.len()];
                for (k, item) in items.iter_mut().enumerate() {
                    if k >= self_test::ITEMS_FIRST_RELEASE && r.remaining() < self_test::ITEM_LEN {
                        break; // an answer of an earlier firmware: the rest stay not checked
                    }
                    *item = SelfTestItem { result: r.u8(), value: r.u32() as i32 };
                }
                Message::SelfTestResult(SelfTestResult { reply, items })
            }
            _ => return Err(PayloadError::UnknownType),
        };
        debug_assert!(!r.overrun(), "layout table and reader disagree for type {msg_type:#04x}");
        debug_assert!(
            r.remaining() == 0 || !to_device(msg_type),
            "layout table and reader disagree for type {msg_type:#04x}"
        );
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_lengths_match_the_table_in_both_versions() {
        for version in [1, 2] {
            for m in crate::testkit::protocol_examples::all_messages() {
                let mut w = Writer::default();
                m.write_payload(version, &mut w);
                if matches!(m.msg_type(), msg_type::TIME_SYNC | msg_type::SELF_TEST_RESULT) && version == 1 {
                    continue; // a revision-1 addition to version 2: not a version-1 message
                }
                // Fields appended after a layout's first release, read when present.
                let later_fields = match m.msg_type() {
                    msg_type::LOG_START if version >= 2 => 4,
                    msg_type::SELF_TEST_RESULT => {
                        (self_test::ITEMS.len() - self_test::ITEMS_FIRST_RELEASE) * self_test::ITEM_LEN
                    }
                    _ => 0,
                };
                if let Some(n) = payload_len(version, m.msg_type()) {
                    assert_eq!(w.buf.len(), n + later_fields, "{m:?}");
                }
                let back = Message::read_payload(version, m.msg_type(), &w.buf).unwrap();
                if version == 2 {
                    assert_eq!(back, m);
                } else {
                    assert_eq!(back.reply().is_answer(), matches!(m, Message::Ack(_) | Message::Nack(_)));
                }
            }
        }
    }

    #[test]
    fn a_self_test_answer_of_the_first_release_reads_its_later_items_as_not_checked() {
        let m = Message::SelfTestResult(crate::testkit::protocol_examples::self_test_result());
        let mut w = Writer::default();
        m.write_payload(2, &mut w);
        let first_release = REPLY_LEN + self_test::ITEMS_FIRST_RELEASE * self_test::ITEM_LEN;
        let Ok(Message::SelfTestResult(t)) =
            Message::read_payload(2, msg_type::SELF_TEST_RESULT, &w.buf[..first_release])
        else {
            panic!("a 98-byte answer is refused")
        };
        let Message::SelfTestResult(full) = m else { unreachable!() };
        assert_eq!(t.items[..self_test::ITEMS_FIRST_RELEASE], full.items[..self_test::ITEMS_FIRST_RELEASE]);
        assert_eq!(t.items[self_test::ITEMS_FIRST_RELEASE], SelfTestItem { result: self_test::NOT_CHECKED, value: 0 });
        assert_eq!(
            Message::read_payload(2, msg_type::SELF_TEST_RESULT, &w.buf[..first_release - 1]),
            Err(PayloadError::BadLength)
        );
    }

    #[test]
    fn a_longer_device_to_host_payload_is_read_a_longer_request_is_not() {
        let status = crate::testkit::protocol_examples::all_messages()[1];
        let mut w = Writer::default();
        status.write_payload(2, &mut w);
        w.bytes(&[0xAA, 0xBB]);
        assert_eq!(Message::read_payload(2, msg_type::STATUS, &w.buf), Ok(status));
        assert_eq!(Message::read_payload(2, msg_type::CAL_GET, &[0]), Err(PayloadError::BadLength));
        assert_eq!(
            Message::read_payload(2, msg_type::COMMAND, &[opcode::SET_RATE, 50, 0]),
            Err(PayloadError::BadLength)
        );
    }

    #[test]
    fn a_log_start_without_session_id_reads_as_session_0() {
        let start = LogStart { log_format: 1, file_no: 3, t_us: 5, rate_hz: 100, session_id: 0xDEAD_BEEF };
        let mut w = Writer::default();
        Message::LogStart(start).write_payload(2, &mut w);
        assert_eq!(w.buf.len(), LOG_START_BASE_LEN + 4);
        assert_eq!(Message::read_payload(2, msg_type::LOG_START, &w.buf), Ok(Message::LogStart(start)));
        let old = Message::read_payload(2, msg_type::LOG_START, &w.buf[..LOG_START_BASE_LEN]);
        assert_eq!(old, Ok(Message::LogStart(LogStart { session_id: 0, ..start })));
    }

    #[test]
    fn calibration_crc() {
        let mut c = Calibration::identity();
        assert!(c.crc_ok() && c.usable());
        assert!(!c.converts_acc() && !c.converts_mag());
        c.acc_x[0] = 1.01;
        assert!(!c.crc_ok());
        assert!(c.converts_acc() && !c.converts_mag());
        let mut c = Calibration::identity();
        c.format = 3;
        c.crc = c.computed_crc();
        assert!(c.crc_ok() && !c.usable(), "a format this crate does not know is not applied");
    }

    #[test]
    fn format_2_carries_the_gyroscope_matrix() {
        let mut c = Calibration::identity();
        c.format = CAL_FORMAT_GYR_MATRIX;
        c.gyr_m = [1.03, 0.01, -0.02, 0.0, 0.97, 0.015, 0.02, -0.01, 1.01];
        c.crc = c.computed_crc();
        assert!(c.usable());
        let mut w = Writer::default();
        Message::CalSet(c).write_payload(2, &mut w);
        assert_eq!(w.buf.len(), CALIBRATION_FORMAT_2_LEN);
        assert_eq!(Message::read_payload(2, msg_type::CAL_SET, &w.buf), Ok(Message::CalSet(c)));
        // Cut to format 1's length, or a format-1 block padded to format 2's: the wrong length.
        assert_eq!(
            Message::read_payload(2, msg_type::CAL_SET, &w.buf[..CALIBRATION_LEN]),
            Err(PayloadError::BadLength)
        );
        let mut w1 = Writer::default();
        Message::CalSet(Calibration::identity()).write_payload(2, &mut w1);
        assert_eq!(w1.buf.len(), CALIBRATION_LEN);
        w1.buf.extend([0; 36]);
        assert_eq!(Message::read_payload(2, msg_type::CAL_SET, &w1.buf), Err(PayloadError::BadLength));
        // The matrix is covered by the CRC.
        c.gyr_m[4] = 0.98;
        assert!(!c.crc_ok());
    }
}
