//! Raw counts of a log → physical units, with the module's calibration model
//! (docs/protocol.md, "Calibration"; the same `apply` functions as the calibration fits).
//!
//! A sensor's part of the calibration block that is exactly the identity's means "not calibrated"
//! (the default set of a module with nothing in flash): the nominal scale factors of DEVICE_INFO
//! are used instead, so an uncalibrated module still gives m/s², rad/s and µT
//! (docs/protocol.md, "Calibration").

use crate::calibration::accelerometer::AccelCalibration;
use crate::calibration::gyroscope::{GyroCalibration, IDENTITY_GAIN};
use crate::calibration::magnetometer::{MagCalibration, MagModel};
use crate::protocol::messages::{cal_flags, Calibration, DeviceInfo};

use super::sd_log::NodeSamples;

/// Standard gravity, m/s² per g.
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;
/// µT per milligauss.
const UT_PER_MGAUSS: f64 = 0.1;

/// What the magnetometer values are in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MagUnit {
    /// Microtesla (nominal scale factor, no calibration).
    Microtesla,
    /// Multiples of the local field magnitude (calibrated onto the unit sphere).
    LocalField,
}

/// One module's samples in physical units, ready for fusion.
#[derive(Clone, Debug, Default)]
pub struct PhysicalSamples {
    /// Time since the first sample of the file, s.
    pub t_s: Vec<f64>,
    pub acc_m_s2: Vec<f32>,
    pub gyr_rad_s: Vec<f32>,
    pub mag: Vec<f32>,
    pub mag_unit: Option<MagUnit>,
    /// On-board orientation converted to ENU, 4 per sample.
    pub onboard_enu_wxyz: Vec<f32>,
}

/// The three sensor models of a module.
#[derive(Clone, Copy, Debug)]
pub struct SensorModels {
    pub acc: AccelCalibration,
    pub gyr: GyroCalibration,
    pub mag: MagCalibration,
    pub mag_unit: MagUnit,
    /// The accelerometer or the magnetometer has a stored calibration (not the identity).
    pub calibrated: bool,
}

impl SensorModels {
    /// The models of a module from its scale factors and calibration block. Each sensor's part
    /// of the block is used when it is not the identity; an identity part means "not calibrated"
    /// and the nominal scale factor applies. (The gyroscope offset and σ are always used: the
    /// module measures them at every start-up, so they are never "uncalibrated".) A block of
    /// another format, or with a wrong CRC, is not used at all.
    pub fn new(info: &DeviceInfo, cal: Option<&Calibration>) -> Self {
        let rad_s_per_count = f64::from(info.gyr_mdps_per_lsb) * 1e-3 * std::f64::consts::PI / 180.0;
        let g_per_count = f64::from(info.acc_mg_per_lsb) * 1e-3;
        let ut_per_count = f64::from(info.mag_mgauss_per_lsb) * UT_PER_MGAUSS;
        let diag = |s: f64| [[s, 0.0, 0.0], [0.0, s, 0.0], [0.0, 0.0, s]];
        let f = |v: &[f32]| v.iter().map(|&x| f64::from(x)).collect::<Vec<_>>();
        let cal = cal.filter(|c| c.usable());
        let acc = match cal {
            Some(c) if c.converts_acc() => {
                let x = f(&c.acc_x);
                AccelCalibration {
                    matrix: [[x[0], x[1], x[2]], [x[3], x[4], x[5]], [x[6], x[7], x[8]], [x[9], x[10], x[11]]],
                    sigma_g: f(&c.acc_sigma_g).try_into().unwrap(),
                    deadband: c.flags & cal_flags::ACC_DEADBAND != 0,
                }
            }
            _ => {
                let a = diag(g_per_count);
                AccelCalibration { matrix: [a[0], a[1], a[2], [0.0; 3]], sigma_g: [0.0; 3], deadband: false }
            }
        };
        let gyr = match cal {
            Some(c) => GyroCalibration {
                offset: f(&c.gyr_offset).try_into().unwrap(),
                sigma: f(&c.gyr_sigma).try_into().unwrap(),
                rad_s_per_raw: rad_s_per_count,
                deadband: c.flags & cal_flags::GYR_DEADBAND != 0,
                // G of a format-2 block (a format-1 block reads as the identity).
                gain: {
                    let m = f(&c.gyr_m);
                    [[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]]]
                },
            },
            None => GyroCalibration {
                offset: [0.0; 3],
                sigma: [0.0; 3],
                rad_s_per_raw: rad_s_per_count,
                deadband: false,
                gain: IDENTITY_GAIN,
            },
        };
        let (mag, mag_unit) = match cal {
            Some(c) if c.converts_mag() => {
                let mr = f(&c.mag_mr);
                let mag = MagCalibration {
                    hard_iron: f(&c.mag_mr0).try_into().unwrap(),
                    soft_iron: [[mr[0], mr[1], mr[2]], [mr[3], mr[4], mr[5]], [mr[6], mr[7], mr[8]]],
                    field_raw: 1.0,
                    target_radius: 1.0,
                    model: MagModel::General,
                };
                (mag, MagUnit::LocalField)
            }
            _ => (MagCalibration { soft_iron: diag(ut_per_count), ..MagCalibration::identity() }, MagUnit::Microtesla),
        };
        let calibrated = cal.is_some_and(|c| c.converts_acc() || c.converts_mag());
        Self { acc, gyr, mag, mag_unit, calibrated }
    }

    /// Convert one module's samples.
    pub fn apply(&self, node: &NodeSamples) -> PhysicalSamples {
        let mut out = PhysicalSamples { mag_unit: Some(self.mag_unit), ..Default::default() };
        self.apply_from(node, &mut out);
        out
    }

    /// Convert the samples of `node` that `out` does not hold yet (a log read in chunks converts
    /// each chunk's samples as they come; the result is `apply`'s, whatever the chunks). The
    /// node's counts may start at sample `node.counts_from` (those before were converted and let
    /// go: `NodeSamples::drop_counts`).
    pub fn apply_from(&self, node: &NodeSamples, out: &mut PhysicalSamples) {
        let (from, n) = (out.t_s.len(), node.len());
        let c = node.counts_from;
        debug_assert!(c <= from, "counts before sample {c} were let go");
        out.t_s.reserve(n - from);
        out.acc_m_s2.reserve(3 * (n - from));
        out.gyr_rad_s.reserve(3 * (n - from));
        out.mag.reserve(3 * (n - from));
        out.onboard_enu_wxyz.reserve(4 * (n - from));
        let t0 = node.t_us.first().copied().unwrap_or(0);
        let v = |a: &[i16], i: usize| [f64::from(a[3 * i]), f64::from(a[3 * i + 1]), f64::from(a[3 * i + 2])];
        for i in from..n {
            // Device time is monotonic µs; an f64 second count keeps µs resolution for decades.
            out.t_s.push(node.t_us[i].wrapping_sub(t0) as f64 * 1e-6);
            let k = i - c; // in the counts kept
            let acc_g = self.acc.apply(v(&node.acc_counts, k));
            out.acc_m_s2.extend(acc_g.map(|x| (x * STANDARD_GRAVITY_M_S2) as f32));
            out.gyr_rad_s.extend(self.gyr.apply(v(&node.gyr_counts, k)).map(|x| x as f32));
            out.mag.extend(self.mag.apply(v(&node.mag_counts, k)).map(|x| x as f32));
            let q = &node.onboard_wxyz[4 * k..4 * k + 4];
            out.onboard_enu_wxyz.extend(onboard_nwu_to_enu([q[0], q[1], q[2], q[3]]));
        }
    }
}

/// The module's on-board quaternion (sensor-to-NWU) as sensor-to-ENU:
/// `q_ENU = [cos 45°, 0, 0, sin 45°] ⊗ q_NWU`.
pub fn onboard_nwu_to_enu(q: [f32; 4]) -> [f32; 4] {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let [w, x, y, z] = q.map(f64::from);
    [h * (w - z), h * (x - y), h * (y + x), h * (z + w)].map(|v| v as f32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::orientation::{angle_between, change_earth_frame, orientation_from_wxyz, EarthFrame};
    use crate::protocol::messages::{CAL_FORMAT, IDENTITY_GYR_M};
    use crate::testkit::protocol_examples;

    fn info() -> DeviceInfo {
        protocol_examples::device_info()
    }

    fn node_with(acc: [i16; 3], gyr: [i16; 3], mag: [i16; 3], q: [f32; 4]) -> NodeSamples {
        NodeSamples {
            t_us: vec![5_000_000, 5_010_000],
            acc_counts: [acc, acc].concat(),
            gyr_counts: [gyr, gyr].concat(),
            mag_counts: [mag, mag].concat(),
            temp_cdeg: vec![0, 0],
            onboard_wxyz: [q, q].concat(),
            flags: vec![0, 0],
            ..Default::default()
        }
    }

    #[test]
    fn uncalibrated_uses_nominal_scales() {
        let info = info();
        let m = SensorModels::new(&info, Some(&Calibration::identity()));
        assert!(!m.calibrated);
        let counts_per_g = (1000.0 / info.acc_mg_per_lsb).round() as i16;
        let p = m.apply(&node_with([0, 0, counts_per_g], [100, 0, 0], [1000, 0, 0], [1.0, 0.0, 0.0, 0.0]));
        assert_eq!(p.t_s, vec![0.0, 0.01]);
        assert!((f64::from(p.acc_m_s2[2]) - STANDARD_GRAVITY_M_S2).abs() < 0.01);
        let expect_rad_s = 100.0 * f64::from(info.gyr_mdps_per_lsb) * 1e-3 * std::f64::consts::PI / 180.0;
        assert!((f64::from(p.gyr_rad_s[0]) - expect_rad_s).abs() < 1e-6);
        assert!((f64::from(p.mag[0]) - 1000.0 * f64::from(info.mag_mgauss_per_lsb) * 0.1).abs() < 1e-3);
        assert_eq!(p.mag_unit, Some(MagUnit::Microtesla));
    }

    #[test]
    fn a_startup_gyroscope_offset_alone_keeps_the_nominal_accelerometer_scale() {
        let info = info();
        let mut cal = Calibration::identity();
        cal.gyr_offset = [20.0, -5.0, 3.0];
        cal.crc = cal.computed_crc();
        let m = SensorModels::new(&info, Some(&cal));
        assert!(!m.calibrated);
        let counts_per_g = (1000.0 / info.acc_mg_per_lsb).round() as i16;
        let p = m.apply(&node_with([0, 0, counts_per_g], [20, -5, 3], [1000, 0, 0], [1.0, 0.0, 0.0, 0.0]));
        assert!((f64::from(p.acc_m_s2[2]) - STANDARD_GRAVITY_M_S2).abs() < 0.01);
        assert_eq!(&p.gyr_rad_s[..3], &[0.0, 0.0, 0.0], "the offset is removed");
        assert_eq!(p.mag_unit, Some(MagUnit::Microtesla));
    }

    #[test]
    fn a_block_of_an_unknown_format_is_not_applied() {
        // A later calibration format (docs/protocol.md, "Extending the protocol"): its bytes are
        // not format 1's layout, so nothing of it is used, not even the gyroscope offset.
        let mut cal = protocol_examples::calibration();
        cal.format = 3;
        cal.crc = cal.computed_crc();
        let m = SensorModels::new(&info(), Some(&cal));
        assert!(!m.calibrated);
        assert_eq!(m.mag_unit, MagUnit::Microtesla);
        assert_eq!(m.gyr.offset, [0.0; 3]);
    }

    #[test]
    fn a_format_2_block_applies_its_gyroscope_matrix_after_the_offset() {
        let cal = protocol_examples::calibration_format_2();
        let info = info();
        let m = SensorModels::new(&info, Some(&cal));
        let k = f64::from(info.gyr_mdps_per_lsb) * 1e-3 * std::f64::consts::PI / 180.0;
        // 1000 counts above the offset on x (well outside the dead band): G's first column.
        let raw = [1014, -3, 0];
        let p = m.apply(&node_with([0, 0, 16000], raw, [200, 100, -300], [1.0, 0.0, 0.0, 0.0]));
        let d = [1014.0 - 14.2f64, 0.0, 0.0]; // y and z within 3σ of their offsets: the dead band
        for r in 0..3 {
            let expect = f64::from(cal.gyr_m[3 * r]) * d[0] * k;
            assert!((f64::from(p.gyr_rad_s[r]) - expect).abs() < 1e-6, "axis {r}: {} vs {expect}", p.gyr_rad_s[r]);
        }
        // The same block in format 1 (G not carried): the identity.
        let mut one = cal;
        one.format = CAL_FORMAT;
        one.gyr_m = IDENTITY_GYR_M;
        one.crc = one.computed_crc();
        let p1 = SensorModels::new(&info, Some(&one)).apply(&node_with(
            [0, 0, 16000],
            raw,
            [200, 100, -300],
            [1.0, 0.0, 0.0, 0.0],
        ));
        assert!((f64::from(p1.gyr_rad_s[0]) - d[0] * k).abs() < 1e-6 && p1.gyr_rad_s[1] == 0.0);
    }

    #[test]
    fn calibrated_block_is_applied_and_onboard_quaternion_turned_to_enu() {
        let cal = protocol_examples::calibration();
        let m = SensorModels::new(&info(), Some(&cal));
        assert!(m.calibrated);
        let q = [0.9f32, 0.1, -0.3, 0.2];
        let p = m.apply(&node_with([100, -50, 16000], [30, 0, 0], [200, 100, -300], q));
        let raw = [100.0, -50.0, 16000.0];
        let x = cal.acc_x.map(f64::from);
        let expect_x_g = raw[0] * x[0] + raw[1] * x[3] + raw[2] * x[6] + x[9];
        assert!((f64::from(p.acc_m_s2[0]) - expect_x_g * STANDARD_GRAVITY_M_S2).abs() < 1e-3);
        assert_eq!(p.mag_unit, Some(MagUnit::LocalField));
        let nwu = orientation_from_wxyz(q.map(f64::from)).unwrap();
        let ours = orientation_from_wxyz([0, 1, 2, 3].map(|k| f64::from(p.onboard_enu_wxyz[k]))).unwrap();
        assert!(angle_between(&ours, &change_earth_frame(&nwu, EarthFrame::Nwu, EarthFrame::Enu)) < 1e-6);
    }
}
