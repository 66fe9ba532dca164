//! Windows of a fixed length in time, centred on each sample: the running-sum walks of the
//! heading constraints (hinge, 2-DoF joint, the start of a movement) all read their sums over
//! the samples within ± half a window of each sample.

use std::ops::Range;

/// For each sample `i` of the increasing time base `t_s` (s), in order, the samples within
/// `half_s` of it: `lo..hi` with `lo` the first at or after `t_s[i] − half_s` and `hi` one past
/// the last at or before `t_s[i] + half_s` (never empty: it holds `i`). Both ends only move
/// forwards, so the whole walk costs O(n).
pub(crate) fn centred_windows(t_s: &[f64], half_s: f64) -> impl Iterator<Item = (usize, Range<usize>)> + '_ {
    let n = t_s.len();
    let (mut lo, mut hi) = (0, 0);
    (0..n).map(move |i| {
        while t_s[lo] < t_s[i] - half_s {
            lo += 1;
        }
        while hi < n && t_s[hi] <= t_s[i] + half_s {
            hi += 1;
        }
        (i, lo..hi)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_hold_the_samples_within_half_a_window_of_each() {
        // Uneven spacing, with a gap: each window is exactly the samples within 0.25 s.
        let t_s = [0.0, 0.1, 0.2, 0.25, 0.3, 1.0, 1.1, 1.4];
        for (i, w) in centred_windows(&t_s, 0.25) {
            let expected: Vec<usize> = (0..t_s.len()).filter(|&k| (t_s[k] - t_s[i]).abs() <= 0.25).collect();
            assert_eq!(w.clone().collect::<Vec<_>>(), expected, "sample {i}");
            assert!(w.contains(&i));
        }
        assert_eq!(centred_windows(&[], 1.0).count(), 0);
    }
}
