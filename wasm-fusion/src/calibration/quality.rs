//! Quality measures of a calibration and the thresholds they are judged by.
//!
//! Magnetometer measures (all in %, scale-free):
//! * **fit error** — RMS of `(|M1| − R) / R` over the points used, where `R` is the target
//!   radius: how far the calibrated points are from the sphere (MotionCal's "magnetic fit
//!   error"; like MotionCal, a fit above [`MAX_FIT_ERROR_PCT`] is refused);
//! * **|B| spread** — `std(|B|) / mean(|B|)` before (raw) and after calibration: a sensor at a
//!   fixed place in a clean field should read the same magnitude in every orientation;
//! * **coverage** — share of [`SPHERE_CELLS`] equal-area cells of the unit sphere that hold at
//!   least one calibrated direction (MotionCal's layout, see [`sphere_cell`]; the least each
//!   model is fitted from is `magnetometer::MagModel::min_coverage_pct`);
//! * **hard iron relative to the field** — `|hard iron| / field`: large values leave less of
//!   the sensor's range for the field and hint at a magnet near the sensor.

/// Number of equal-area cells the sphere is divided into for the coverage (MotionCal's 100).
pub const SPHERE_CELLS: usize = 100;

/// Calibrations whose fit error is above this are refused (MotionCal's limit), %.
pub const MAX_FIT_ERROR_PCT: f64 = 6.0;

/// Hard iron above this share of the field (%) is named as the likely cause when the |B| spread
/// after calibration is above [`WARN_SPREAD_AFTER_PCT`]: a large offset alone does no harm (the
/// calibration removes it); what it risks is the range, see [`WARN_RANGE_USED_PCT`].
pub const WARN_HARD_IRON_PCT: f64 = 100.0;

/// |B| spread after calibration above which the report warns, % (the wizard's pass limit).
pub const WARN_SPREAD_AFTER_PCT: f64 = 1.5;

/// Above this share of the magnetometer's full scale reached by the raw readings on some axis
/// (hard iron plus the ellipsoid's extent), the report warns, %: a little more field (a magnet
/// coming nearer, a different place) would saturate the sensor.
pub const WARN_RANGE_USED_PCT: f64 = 80.0;

/// The warning for raw readings that reach `range_used_pct` of the full scale, if above the limit.
pub fn range_warning(range_used_pct: f64) -> Option<String> {
    (range_used_pct > WARN_RANGE_USED_PCT).then(|| {
        format!(
            "the raw magnetometer readings reach {range_used_pct:.0} % of its range (hard iron plus the field): a magnet or iron nearer the module would saturate it; move the magnet or magnetised part away, or choose a larger range"
        )
    })
}

/// Sine of the latitude boundaries of MotionCal's bands, north to south, and the cells per
/// band. Area on a sphere is proportional to the height of the band (Archimedes), so each
/// band holds one cell per 0.02 of height: 1 + 15 + 34 + 34 + 15 + 1 = 100 equal cells.
const BAND_TOP_Z: [f64; 6] = [1.0, 0.98, 0.68, 0.0, -0.68, -0.98];
const BAND_CELLS: [usize; 6] = [1, 15, 34, 34, 15, 1];

/// Index (0..[`SPHERE_CELLS`]) of the equal-area cell holding direction `v` (any length > 0).
pub fn sphere_cell(v: [f64; 3]) -> usize {
    let norm = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let z = v[2] / norm;
    let band = (1..BAND_TOP_Z.len()).take_while(|&b| z < BAND_TOP_Z[b]).count();
    let first: usize = BAND_CELLS[..band].iter().sum();
    let longitude = v[1].atan2(v[0]) + std::f64::consts::PI; // [0, 2π]
    let cells = BAND_CELLS[band];
    first + ((longitude / (2.0 * std::f64::consts::PI) * cells as f64) as usize).min(cells - 1)
}

/// Unit vector at the middle of cell `cell` (the inverse of [`sphere_cell`], for drawing the
/// coverage).
pub fn cell_centre(cell: usize) -> [f64; 3] {
    let mut first = 0;
    for band in 0..BAND_CELLS.len() {
        let cells = BAND_CELLS[band];
        if cell < first + cells {
            let bottom = if band + 1 < BAND_TOP_Z.len() { BAND_TOP_Z[band + 1] } else { -1.0 };
            let z = 0.5 * (BAND_TOP_Z[band] + bottom);
            let longitude = (cell - first) as f64 + 0.5;
            let phi = longitude / cells as f64 * 2.0 * std::f64::consts::PI - std::f64::consts::PI;
            let r = (1.0 - z * z).sqrt();
            return [r * phi.cos(), r * phi.sin(), z];
        }
        first += cells;
    }
    panic!("cell {cell} is not below {SPHERE_CELLS}")
}

/// Which cells hold at least one of the directions.
pub fn cells_hit<I: IntoIterator<Item = [f64; 3]>>(directions: I) -> [bool; SPHERE_CELLS] {
    let mut hit = [false; SPHERE_CELLS];
    for d in directions {
        hit[sphere_cell(d)] = true;
    }
    hit
}

/// Share of the sphere's cells that hold at least one of the directions, %.
pub fn coverage_pct<I: IntoIterator<Item = [f64; 3]>>(directions: I) -> f64 {
    let hit = cells_hit(directions);
    100.0 * hit.iter().filter(|&&h| h).count() as f64 / SPHERE_CELLS as f64
}

/// `std / mean` of the magnitudes of the vectors, % (population std).
pub fn magnitude_spread_pct<I: IntoIterator<Item = [f64; 3]>>(vectors: I) -> f64 {
    let (mut n, mut sum, mut sum2) = (0.0, 0.0, 0.0);
    for v in vectors {
        let m = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        n += 1.0;
        sum += m;
        sum2 += m * m;
    }
    let mean = sum / n;
    100.0 * (sum2 / n - mean * mean).max(0.0).sqrt() / mean
}

/// Quality of a magnetometer calibration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagQuality {
    /// RMS distance of the calibrated points from the target sphere, % of its radius.
    pub fit_error_pct: f64,
    /// |B| spread of the raw points, %.
    pub spread_before_pct: f64,
    /// |B| spread of the calibrated points, %.
    pub spread_after_pct: f64,
    /// Share of the sphere's equal-area cells holding calibrated directions, %.
    pub coverage_pct: f64,
    /// |hard iron| relative to the fitted field magnitude, %.
    pub hard_iron_pct_of_field: f64,
    /// Points the final fit used (all figures above are over these).
    pub points_used: usize,
    /// Points left out of the refit as outliers.
    pub outliers_removed: usize,
}

impl MagQuality {
    /// Human-readable warnings (empty when all measures are within their thresholds). A fit
    /// error above [`MAX_FIT_ERROR_PCT`] is not a warning: the calibration refuses it.
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        if self.spread_after_pct > self.spread_before_pct {
            w.push(format!(
                "the calibration did not reduce the |B| spread ({:.1} % → {:.1} %): the sensor needs none, or the field changed while turning",
                self.spread_before_pct, self.spread_after_pct
            ));
        }
        if self.hard_iron_pct_of_field > WARN_HARD_IRON_PCT && self.spread_after_pct > WARN_SPREAD_AFTER_PCT {
            w.push(format!(
                "|B| still varies by {:.1} % and the hard iron is {:.0} % of the field: a magnet or magnetised part close to the sensor may be distorting the field; move it away",
                self.spread_after_pct, self.hard_iron_pct_of_field
            ));
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testkit::seeded_rng::SplitMix64;

    #[test]
    fn cell_centres_lie_in_their_cells() {
        for cell in 0..SPHERE_CELLS {
            assert_eq!(sphere_cell(cell_centre(cell)), cell);
        }
    }

    #[test]
    fn cells_are_equal_area() {
        // Uniform directions fill each cell with the same expected count.
        let mut rng = SplitMix64::new(1);
        let n = 200_000;
        let mut counts = [0usize; SPHERE_CELLS];
        for _ in 0..n {
            counts[sphere_cell(rng.unit_vector())] += 1;
        }
        let expected = n as f64 / SPHERE_CELLS as f64;
        for (cell, &c) in counts.iter().enumerate() {
            // 5 σ of a binomial count is about 7 % of 2000.
            assert!((c as f64 - expected).abs() < 0.08 * expected, "cell {cell}: {c} vs {expected}");
        }
        assert_eq!(BAND_CELLS.iter().sum::<usize>(), SPHERE_CELLS);
    }

    #[test]
    fn poles() {
        assert_eq!(sphere_cell([0.0, 0.0, 1.0]), 0);
        assert_eq!(sphere_cell([0.0, 0.0, -1.0]), SPHERE_CELLS - 1);
    }

    #[test]
    fn magnitude_spread() {
        assert!(magnitude_spread_pct([[3.0, 4.0, 0.0], [0.0, 0.0, 5.0]]) < 1e-12);
        assert!((magnitude_spread_pct([[1.0, 0.0, 0.0], [0.0, 3.0, 0.0]]) - 50.0).abs() < 1e-12);
    }
}
