//! Zero-phase low-pass (the crate's second-order Butterworth run forwards, then backwards):
//! event times found on the filtered signal are not delayed, whatever the sampling rate.

use crate::filters::lowpass::{Lowpass, LowpassCoeffs};
use std::f64::consts::{PI, SQRT_2};

/// Filter 3-vectors sampled at `dt_s` with a cut-off of `cutoff_hz` (kept below Nyquist).
pub fn zero_phase_lowpass3(x: &[[f64; 3]], dt_s: f64, cutoff_hz: f64) -> Vec<[f64; 3]> {
    // LowpassCoeffs takes the time constant τ with fc = √2 / (2π τ).
    let c = LowpassCoeffs::new(SQRT_2 / (2.0 * PI * cutoff_hz), dt_s);
    let mut forward = Lowpass::<3>::default();
    let mut y: Vec<[f64; 3]> = x.iter().map(|v| forward.filter(*v, &c, dt_s)).collect();
    let mut backward = Lowpass::<3>::default();
    for v in y.iter_mut().rev() {
        *v = backward.filter(*v, &c, dt_s);
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_delay_and_noise_removed() {
        let dt = 0.01;
        let x: Vec<[f64; 3]> = (0..1000)
            .map(|i| {
                let t = i as f64 * dt;
                let v = (2.0 * PI * 1.0 * t).sin() + 0.3 * (2.0 * PI * 40.0 * t).sin();
                [v, -v, 0.0]
            })
            .collect();
        let y = zero_phase_lowpass3(&x, dt, 8.0);
        // The 1 Hz peak at t = 5.25 s stays where it is; the 40 Hz part is gone.
        let peak = (500..560).max_by(|&a, &b| y[a][0].total_cmp(&y[b][0])).unwrap();
        assert_eq!(peak, 525);
        assert!((y[525][0] - 1.0).abs() < 0.03, "{}", y[525][0]);
    }
}
