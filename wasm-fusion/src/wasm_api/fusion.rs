//! Fusion API. Two ways in:
//! * batch: whole recordings as typed arrays, one call ([`fuse`]);
//! * streaming: one sample in, orientation out ([`StreamingFilter`]).
//!
//! Units: time s, accelerometer m/s², gyroscope rad/s, magnetometer µT. Quaternions are
//! `[w, x, y, z]`, sensor-to-earth in the requested earth frame ("nwu", "enu" or "ned").

use wasm_bindgen::prelude::*;

use crate::filters::registry::{build_online, run_batch, FILTER_NAMES};
use crate::filters::{flags, MargSample, OrientationFilter, SampleSeries};
use crate::orientation::{change_earth_frame, near_default_gimbal_lock, EarthFrame, EulerZyx};

fn frame(name: &str) -> Result<EarthFrame, JsError> {
    EarthFrame::parse(name).ok_or_else(|| JsError::new(&format!("unknown earth frame '{name}' (use nwu, enu or ned)")))
}

/// Version of this crate.
#[wasm_bindgen(js_name = version)]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_string()
}

/// Names of the filters, the default first.
#[wasm_bindgen(js_name = filterNames)]
pub fn filter_names() -> Vec<String> {
    FILTER_NAMES.iter().map(|s| s.to_string()).collect()
}

/// Names of the flag bits, bit 0 first.
#[wasm_bindgen(js_name = flagNames)]
pub fn flag_names() -> Vec<String> {
    flags::NAMES.iter().map(|s| s.to_string()).collect()
}

/// Result of a batch run.
#[wasm_bindgen]
pub struct FusionResult {
    quat_wxyz: Vec<f64>,
    flags: Vec<u16>,
    bias_rad_s: Vec<f64>,
}

impl From<crate::filters::BatchOutput> for FusionResult {
    fn from(out: crate::filters::BatchOutput) -> Self {
        Self { quat_wxyz: out.quat_wxyz, flags: out.flags, bias_rad_s: out.bias_rad_s }
    }
}

#[wasm_bindgen]
impl FusionResult {
    /// Number of samples.
    #[wasm_bindgen(getter)]
    pub fn length(&self) -> usize {
        self.flags.len()
    }
    /// Quaternions, 4 per sample `[w, x, y, z]`.
    pub fn quaternions(&self) -> Vec<f32> {
        self.quat_wxyz.iter().map(|&v| v as f32).collect()
    }
    /// Flag bits per sample (see `flagNames`).
    pub fn flags(&self) -> Vec<u16> {
        self.flags.clone()
    }
    /// Gyroscope bias estimate, 3 per sample (rad/s); empty when the filter has none.
    #[wasm_bindgen(js_name = biasRadS)]
    pub fn bias_rad_s(&self) -> Vec<f64> {
        self.bias_rad_s.clone()
    }
    /// Euler angles `[yaw, pitch, roll]` in degrees, 3 per sample.
    #[wasm_bindgen(js_name = eulerDeg)]
    pub fn euler_deg(&self) -> Vec<f32> {
        euler_deg_from_quaternions(&self.quaternions())
    }
}

fn orientation_at(q: &[f32]) -> Option<crate::orientation::Orientation> {
    crate::orientation::orientation_from_wxyz([0, 1, 2, 3].map(|k| f64::from(q[k])))
}

/// Euler angles `[yaw, pitch, roll]` (degrees, 3 per sample) of quaternions `[w, x, y, z]`
/// (4 per sample); NaN where a quaternion is invalid.
pub(crate) fn euler_deg_from_quaternions(quat_wxyz: &[f32]) -> Vec<f32> {
    let mut out = Vec::with_capacity(quat_wxyz.len() / 4 * 3);
    for q in quat_wxyz.chunks_exact(4) {
        match orientation_at(q) {
            Some(q) => out.extend(EulerZyx::from_orientation(&q).to_degrees().map(|v| v as f32)),
            None => out.extend_from_slice(&[f32::NAN; 3]),
        }
    }
    out
}

/// Angle between two orientation tracks sample by sample, degrees (NaN where either is invalid).
pub(crate) fn angle_between_deg(a_wxyz: &[f32], b_wxyz: &[f32]) -> Vec<f32> {
    a_wxyz
        .chunks_exact(4)
        .zip(b_wxyz.chunks_exact(4))
        .map(|(a, b)| match (orientation_at(a), orientation_at(b)) {
            (Some(a), Some(b)) => crate::orientation::angle_between(&a, &b).to_degrees() as f32,
            _ => f32::NAN,
        })
        .collect()
}

/// Fuse a whole recording. `acc`, `gyr` and `mag` hold 3 values per sample (x, y, z);
/// `mag` may be empty (6D). `params` is `"key=value;…"` (empty for the defaults).
#[wasm_bindgen]
pub fn fuse(
    filter: &str,
    params: &str,
    t_s: &[f64],
    acc_m_s2: &[f32],
    gyr_rad_s: &[f32],
    mag_ut: &[f32],
    earth_frame: &str,
) -> Result<FusionResult, JsError> {
    let series = SampleSeries::new(t_s, acc_m_s2, gyr_rad_s, mag_ut).map_err(|e| JsError::new(&e))?;
    let out = run_batch(filter, params, &series, frame(earth_frame)?).map_err(|e| JsError::new(&e))?;
    Ok(out.into())
}

/// A filter fed one sample at a time (live streams).
#[wasm_bindgen]
pub struct StreamingFilter {
    inner: Box<dyn OrientationFilter>,
    frame: EarthFrame,
    last_flags: u16,
}

#[wasm_bindgen]
impl StreamingFilter {
    #[wasm_bindgen(constructor)]
    pub fn new(filter: &str, params: &str, earth_frame: &str) -> Result<StreamingFilter, JsError> {
        Ok(Self {
            inner: build_online(filter, params).map_err(|e| JsError::new(&e))?,
            frame: frame(earth_frame)?,
            last_flags: 0,
        })
    }

    /// Process one sample: accelerometer and gyroscope 3 values each, magnetometer 3 values or
    /// none (empty, or NaN); returns its flags.
    pub fn update(&mut self, t_s: f64, acc_m_s2: &[f64], gyr_rad_s: &[f64], mag_ut: &[f64]) -> Result<u16, JsError> {
        let (a, g, m) = (acc_m_s2, gyr_rad_s, mag_ut);
        if a.len() != 3 || g.len() != 3 || !(m.is_empty() || m.len() == 3) {
            return Err(JsError::new(
                "accelerometer and gyroscope need 3 values (x, y, z), the magnetometer 3 or none",
            ));
        }
        let mag_ut = if m.is_empty() { [f64::NAN; 3] } else { [m[0], m[1], m[2]] };
        let s = MargSample { t_s, acc_m_s2: [a[0], a[1], a[2]], gyr_rad_s: [g[0], g[1], g[2]], mag_ut };
        let mut f = self.inner.update(&s);
        if near_default_gimbal_lock(&self.inner.orientation()) {
            f |= flags::NEAR_GIMBAL_LOCK;
        }
        self.last_flags = f;
        Ok(f)
    }

    /// Current orientation `[w, x, y, z]` (double precision: one sample, no memory concern).
    pub fn quaternion(&self) -> Vec<f64> {
        let q = change_earth_frame(&self.inner.orientation(), self.inner.earth_frame(), self.frame);
        vec![q.w, q.i, q.j, q.k]
    }

    /// Current `[yaw, pitch, roll]`, degrees.
    #[wasm_bindgen(js_name = eulerDeg)]
    pub fn euler_deg(&self) -> Vec<f64> {
        let q = change_earth_frame(&self.inner.orientation(), self.inner.earth_frame(), self.frame);
        EulerZyx::from_orientation(&q).to_degrees().to_vec()
    }

    /// Flags of the last update.
    #[wasm_bindgen(getter, js_name = lastFlags)]
    pub fn last_flags(&self) -> u16 {
        self.last_flags
    }

    /// Gyroscope bias estimate `[bx, by, bz, σx, σy, σz]` in rad/s, or empty.
    #[wasm_bindgen(js_name = biasEstimate)]
    pub fn bias_estimate(&self) -> Vec<f64> {
        self.inner.bias_estimate().map(|b| [b.bias_rad_s, b.sigma_rad_s].concat()).unwrap_or_default()
    }
}
