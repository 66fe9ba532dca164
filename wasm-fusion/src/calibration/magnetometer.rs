//! Magnetometer hard- and soft-iron calibration (paper eq. 9): `M1 = MR · (M − MR0)`.
//!
//! The raw points of a module turned through all orientations lie on an ellipsoid; its centre
//! is the hard iron `MR0` and its shape the soft iron. The fit is Yury Petrov's linear least
//! squares ellipsoid fit (`ellipsoid_fit.m`, 2015): the general quadric
//!
//! `A x² + B y² + C z² + 2D xy + 2E xz + 2F yz + 2G x + 2H y + 2I z + J = 0`
//!
//! with the constraint `A + B + C = −3` (Petrov's sign), which fixes the scale without
//! ruling out any ellipsoid. Writing `A = u₁ + u₂ − 1`, `B = u₁ − 2u₂ − 1`, `C = u₂ − 2u₁ − 1`
//! turns it into the unconstrained problem
//!
//! `u₁ (x² + y² − 2z²) + u₂ (x² + z² − 2y²) + 2u₃ xy + 2u₄ xz + 2u₅ yz + 2u₆ x + 2u₇ y + 2u₈ z + u₉ = x² + y² + z²`.
//!
//! Two constrained variants for poor coverage drop unknowns: **axis-aligned** (`u₃ = u₄ = u₅
//! = 0`, the ellipsoid's axes are the sensor's) and **sphere** (also `u₁ = u₂ = 0`: hard iron
//! only). The normal equations of all three come from one 9×9 matrix accumulated in one pass
//! over the points, after centring and scaling them for conditioning.
//!
//! `MR` is the symmetric `V · diag(R / rᵢ) · Vᵀ` (`V` the ellipsoid's axes, `rᵢ` its radii, `R`
//! the target radius): it maps the ellipsoid onto a sphere without rotating the points.

use nalgebra::{Matrix3, SMatrix, SVector, SymmetricEigen, Vector3};

use super::order_statistics::{robust_sigma, select_in_place};
use super::quality::{self, MagQuality};
use super::{check_finite, CalibrationError};

/// Ellipsoid model of the fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MagModel {
    /// Any ellipsoid (9 parameters): hard iron, soft iron, axis gains and non-orthogonality.
    General,
    /// Ellipsoid with axes along the sensor's (6 parameters): hard iron and axis gains.
    AxisAligned,
    /// Sphere (4 parameters): hard iron only.
    Sphere,
}

impl MagModel {
    /// Most to least general: the order the automatic choice tries.
    pub const ALL: [MagModel; 3] = [MagModel::General, MagModel::AxisAligned, MagModel::Sphere];

    pub fn name(self) -> &'static str {
        match self {
            MagModel::General => "general",
            MagModel::AxisAligned => "axis_aligned",
            MagModel::Sphere => "sphere",
        }
    }

    /// Least coverage of the sphere at which the model is fitted, % ([`quality::coverage_pct`]).
    /// The general quadric has 9 free parameters and tilts freely on a partial cloud; the
    /// axis-aligned (6) and sphere (4) variants need less. A full octant reaches about 20 % (the
    /// cells it touches), so the sphere's limit rejects "one octant only".
    pub fn min_coverage_pct(self) -> f64 {
        match self {
            MagModel::General => 60.0,
            MagModel::AxisAligned => 40.0,
            MagModel::Sphere => 25.0,
        }
    }

    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Indices into the 9 unknowns `u₁…u₉` (0-based) that this model fits.
    fn unknowns(self) -> &'static [usize] {
        match self {
            MagModel::General => &[0, 1, 2, 3, 4, 5, 6, 7, 8],
            MagModel::AxisAligned => &[0, 1, 5, 6, 7, 8],
            MagModel::Sphere => &[5, 6, 7, 8],
        }
    }
}

/// Radius of the sphere the calibration maps onto.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TargetRadius {
    /// The fitted field magnitude (geometric mean of the radii): output in the raw unit.
    FitField,
    /// 1: output is the field direction with unit magnitude.
    Unit,
    /// A given local field magnitude (e.g. from a geomagnetic model, in µT): output in its unit.
    Field(f64),
}

/// Settings of the magnetometer calibration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagSettings {
    /// Model to fit; `None` = the most general one the coverage supports.
    pub model: Option<MagModel>,
    /// Radius of the calibrated sphere.
    pub target: TargetRadius,
    /// Points whose fit residual is above this many robust σ are outliers (refit without them).
    pub outlier_sigma: f64,
    /// At most this share of the points is left out as outliers.
    pub max_outlier_fraction: f64,
}

impl Default for MagSettings {
    fn default() -> Self {
        Self { model: None, target: TargetRadius::FitField, outlier_sigma: 4.0, max_outlier_fraction: 0.05 }
    }
}

/// Least number of points for any fit (a few times the 9 unknowns of the general model).
pub const MIN_POINTS: usize = 30;

/// Radius residuals (relative) below this are never outliers: far below any sensor's noise.
const MIN_OUTLIER_RESIDUAL: f64 = 1e-6;

/// Points thinner than this in their thinnest direction (σ_min / σ_max of the cloud) lie in a
/// plane: the module was turned about one axis only.
const MIN_THICKNESS_RATIO: f64 = 0.1;

/// A magnetometer calibration: `calibrated = soft_iron · (raw − hard_iron)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagCalibration {
    /// Ellipsoid centre `MR0`, raw unit.
    pub hard_iron: [f64; 3],
    /// `MR`, row-major, target unit per raw unit.
    pub soft_iron: [[f64; 3]; 3],
    /// Fitted field magnitude (geometric mean of the ellipsoid radii), raw unit.
    pub field_raw: f64,
    /// Radius of the calibrated sphere, target unit.
    pub target_radius: f64,
    pub model: MagModel,
}

impl MagCalibration {
    /// The largest share of `full_scale_raw` (e.g. 32768 counts) the raw readings of a clean
    /// field reach on any axis, %: |hard iron| plus the ellipsoid's half-extent along the axis
    /// (`target_radius` × the norm of that row of MR⁻¹).
    pub fn range_used_pct(&self, full_scale_raw: f64) -> f64 {
        let mr = nalgebra::Matrix3::from_fn(|r, c| self.soft_iron[r][c]);
        let Some(inv) = mr.try_inverse() else { return f64::INFINITY };
        (0..3)
            .map(|i| 100.0 * (self.hard_iron[i].abs() + self.target_radius * inv.row(i).norm()) / full_scale_raw)
            .fold(0.0, f64::max)
    }

    /// The identity calibration (no offset, unit matrix).
    pub fn identity() -> Self {
        Self {
            hard_iron: [0.0; 3],
            soft_iron: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            field_raw: 1.0,
            target_radius: 1.0,
            model: MagModel::General,
        }
    }

    /// Calibrate one sample: `MR · (raw − MR0)`.
    #[inline]
    pub fn apply(&self, raw: [f64; 3]) -> [f64; 3] {
        let d = [raw[0] - self.hard_iron[0], raw[1] - self.hard_iron[1], raw[2] - self.hard_iron[2]];
        let m = &self.soft_iron;
        [
            m[0][0] * d[0] + m[0][1] * d[1] + m[0][2] * d[2],
            m[1][0] * d[0] + m[1][1] * d[1] + m[1][2] * d[2],
            m[2][0] * d[0] + m[2][1] * d[1] + m[2][2] * d[2],
        ]
    }
}

/// A fitted ellipsoid `(p − centre)ᵀ · axes · diag(1/radii²) · axesᵀ · (p − centre) = 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipsoid {
    /// Raw unit.
    pub centre: [f64; 3],
    /// Semi-axis lengths, raw unit, in the order of the columns of `axes`.
    pub radii: [f64; 3],
    /// Unit semi-axis directions as columns.
    pub axes: Matrix3<f64>,
}

impl Ellipsoid {
    /// The calibration mapping this ellipsoid onto a sphere of the `target` radius.
    pub fn calibration(&self, model: MagModel, target: TargetRadius) -> MagCalibration {
        let field_raw = (self.radii[0] * self.radii[1] * self.radii[2]).cbrt();
        let target_radius = match target {
            TargetRadius::FitField => field_raw,
            TargetRadius::Unit => 1.0,
            TargetRadius::Field(b) => b,
        };
        let scale = Matrix3::from_diagonal(&Vector3::from(self.radii.map(|r| target_radius / r)));
        let mr = self.axes * scale * self.axes.transpose();
        MagCalibration {
            hard_iron: self.centre,
            soft_iron: [
                [mr[(0, 0)], mr[(0, 1)], mr[(0, 2)]],
                [mr[(1, 0)], mr[(1, 1)], mr[(1, 2)]],
                [mr[(2, 0)], mr[(2, 1)], mr[(2, 2)]],
            ],
            field_raw,
            target_radius,
            model,
        }
    }
}

/// Shift and scale that bring the points near the unit sphere at the origin (conditioning).
#[derive(Clone, Copy, Debug)]
struct Normalisation {
    mean: [f64; 3],
    scale: f64,
    /// Smallest over largest principal standard deviation of the cloud.
    thickness: f64,
}

fn normalisation(points: &[[f64; 3]], keep: Option<&[bool]>) -> Normalisation {
    let used = || points.iter().enumerate().filter(|(i, _)| keep.is_none_or(|k| k[*i])).map(|(_, p)| p);
    let (mut n, mut sum) = (0.0, [0.0; 3]);
    for p in used() {
        n += 1.0;
        for a in 0..3 {
            sum[a] += p[a];
        }
    }
    let mean = sum.map(|s| s / n);
    let mut cov = Matrix3::zeros();
    for p in used() {
        let d = Vector3::new(p[0] - mean[0], p[1] - mean[1], p[2] - mean[2]);
        cov += d * d.transpose();
    }
    cov /= n;
    let scale = cov.trace().sqrt().max(f64::MIN_POSITIVE);
    let ev = SymmetricEigen::new(cov).eigenvalues;
    Normalisation { mean, scale, thickness: (ev.min().max(0.0) / ev.max()).sqrt() }
}

/// The 9 regressors of Petrov's fit for one (normalised) point, and the right-hand side.
#[inline(always)]
fn regressors(x: f64, y: f64, z: f64) -> ([f64; 9], f64) {
    let (xx, yy, zz) = (x * x, y * y, z * z);
    (
        [xx + yy - 2.0 * zz, xx + zz - 2.0 * yy, 2.0 * x * y, 2.0 * x * z, 2.0 * y * z, 2.0 * x, 2.0 * y, 2.0 * z, 1.0],
        xx + yy + zz,
    )
}

/// Normal equations `N u = b` of the full 9-unknown problem, accumulated in one pass.
struct NormalEquations {
    n: SMatrix<f64, 9, 9>,
    b: SVector<f64, 9>,
}

fn normal_equations(points: &[[f64; 3]], keep: Option<&[bool]>, norm: &Normalisation) -> NormalEquations {
    // Upper triangle only (45 products per point), mirrored at the end.
    let mut n = [[0.0f64; 9]; 9];
    let mut b = [0.0f64; 9];
    let inv = 1.0 / norm.scale;
    for (i, p) in points.iter().enumerate() {
        if keep.is_some_and(|k| !k[i]) {
            continue;
        }
        let (d, rhs) =
            regressors((p[0] - norm.mean[0]) * inv, (p[1] - norm.mean[1]) * inv, (p[2] - norm.mean[2]) * inv);
        for r in 0..9 {
            let dr = d[r];
            b[r] += dr * rhs;
            for c in r..9 {
                n[r][c] += dr * d[c];
            }
        }
    }
    let mut nm = SMatrix::<f64, 9, 9>::zeros();
    for r in 0..9 {
        for c in r..9 {
            nm[(r, c)] = n[r][c];
            nm[(c, r)] = n[r][c];
        }
    }
    NormalEquations { n: nm, b: SVector::from(b) }
}

/// Solve the normal equations of `model` and turn the quadric into an ellipsoid in raw units.
fn solve(ne: &NormalEquations, model: MagModel, norm: &Normalisation) -> Result<Ellipsoid, CalibrationError> {
    // Unknowns the model leaves out are pinned to 0 by an identity row and column, so every
    // model solves the same fixed-size 9×9 system (one small Cholesky in the WASM build).
    let fitted = |i: usize| model.unknowns().contains(&i);
    let n = SMatrix::<f64, 9, 9>::from_fn(|r, c| match (fitted(r), fitted(c)) {
        (true, true) => ne.n[(r, c)],
        _ if r == c => 1.0,
        _ => 0.0,
    });
    let b = SVector::<f64, 9>::from_fn(|r, _| if fitted(r) { ne.b[r] } else { 0.0 });
    let u = n.cholesky().ok_or(CalibrationError::NotAnEllipsoid)?.solve(&b);
    // Quadric coefficients (Petrov's v), normalised units.
    let q3 = Matrix3::new(
        u[0] + u[1] - 1.0,
        u[2],
        u[3],
        u[2],
        u[0] - 2.0 * u[1] - 1.0,
        u[4],
        u[3],
        u[4],
        u[1] - 2.0 * u[0] - 1.0,
    );
    let ghi = Vector3::new(u[5], u[6], u[7]);
    let centre = q3.try_inverse().ok_or(CalibrationError::NotAnEllipsoid)? * -ghi;
    // Value of the quadric at the centre: (p − c)ᵀ Q (p − c) = −k on the surface.
    let at_centre = u[8] + ghi.dot(&centre);
    if !(at_centre.abs() > 1e-300) {
        return Err(CalibrationError::NotAnEllipsoid);
    }
    let shape = SymmetricEigen::new(q3 / -at_centre);
    if !shape.eigenvalues.iter().all(|&l| l > 0.0 && l.is_finite()) {
        return Err(CalibrationError::NotAnEllipsoid);
    }
    let radii = shape.eigenvalues.map(|l| norm.scale / l.sqrt());
    let c = norm.mean;
    let centre = [c[0] + norm.scale * centre[0], c[1] + norm.scale * centre[1], c[2] + norm.scale * centre[2]];
    let e = Ellipsoid { centre, radii: [radii[0], radii[1], radii[2]], axes: shape.eigenvectors };
    if e.centre.iter().chain(e.radii.iter()).chain(e.axes.iter()).all(|v| v.is_finite()) {
        Ok(e)
    } else {
        Err(CalibrationError::NotAnEllipsoid)
    }
}

/// Fit an ellipsoid of the given model to raw points (no coverage or outlier handling).
pub fn fit_ellipsoid(points: &[[f64; 3]], model: MagModel) -> Result<Ellipsoid, CalibrationError> {
    check_points(points)?;
    let norm = normalisation(points, None);
    check_thickness(&norm)?;
    solve(&normal_equations(points, None, &norm), model, &norm)
}

fn check_points(points: &[[f64; 3]]) -> Result<(), CalibrationError> {
    check_finite(points)?;
    if points.len() < MIN_POINTS {
        return Err(CalibrationError::TooFewPoints { got: points.len(), need: MIN_POINTS });
    }
    Ok(())
}

fn check_thickness(norm: &Normalisation) -> Result<(), CalibrationError> {
    if !(norm.thickness >= MIN_THICKNESS_RATIO) {
        return Err(CalibrationError::PointsInPlane { thickness_pct: 100.0 * norm.thickness });
    }
    Ok(())
}

/// A magnetometer calibration with its quality.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagFit {
    pub calibration: MagCalibration,
    pub ellipsoid: Ellipsoid,
    pub quality: MagQuality,
}

/// Calibrate from raw points of a module turned through many orientations (any raw unit).
///
/// Steps: checks (finite, enough points, not planar) → fit of the model, or (automatic) of the
/// most general model whose calibrated points cover at least
/// [`MagModel::min_coverage_pct`] of the sphere → refit without the outliers (residual above
/// `outlier_sigma` robust σ, at most `max_outlier_fraction`) → quality.
pub fn calibrate(points: &[[f64; 3]], settings: &MagSettings) -> Result<MagFit, CalibrationError> {
    if !(settings.outlier_sigma > 0.0) || !(0.0..1.0).contains(&settings.max_outlier_fraction) {
        return Err(CalibrationError::InvalidSetting(
            "outlier_sigma must be > 0 and max_outlier_fraction in [0, 1)".into(),
        ));
    }
    if let TargetRadius::Field(b) = settings.target {
        if !(b > 0.0 && b.is_finite()) {
            return Err(CalibrationError::InvalidSetting(format!("the target field magnitude {b} must be positive")));
        }
    }
    check_points(points)?;
    let norm = normalisation(points, None);
    check_thickness(&norm)?;
    let ne = normal_equations(points, None, &norm);

    // The most general model that yields an ellipsoid (a general quadric on a partial cloud
    // can come out as a hyperboloid) and whose calibrated points cover enough of the sphere.
    let candidates: &[MagModel] = match &settings.model {
        Some(m) => std::slice::from_ref(m),
        None => &MagModel::ALL,
    };
    let mut result = Err(CalibrationError::NotAnEllipsoid);
    for &model in candidates {
        let Ok(e) = solve(&ne, model, &norm) else { continue };
        let cal = e.calibration(model, TargetRadius::Unit);
        let coverage_pct = quality::coverage_pct(points.iter().map(|p| cal.apply(*p)));
        let need_pct = model.min_coverage_pct();
        if coverage_pct >= need_pct {
            result = Ok((model, e));
            break;
        }
        result = Err(CalibrationError::PoorCoverage { coverage_pct, need_pct });
    }
    let (model, mut ellipsoid) = result?;

    // Robust refit without the worst points.
    let mut keep = vec![true; points.len()];
    let cal = ellipsoid.calibration(model, TargetRadius::Unit);
    let residuals: Vec<f64> = points.iter().map(|p| norm3(cal.apply(*p)) - 1.0).collect();
    // The floor keeps a (near) noise-free fit from calling rounding errors outliers.
    let limit = (settings.outlier_sigma * robust_sigma(&residuals)).max(MIN_OUTLIER_RESIDUAL);
    let mut worst: Vec<usize> = (0..points.len()).filter(|&i| residuals[i].abs() > limit).collect();
    let cap = (settings.max_outlier_fraction * points.len() as f64) as usize;
    if worst.len() > cap {
        // Keep the `cap` largest residuals.
        let mut abs: Vec<f64> = worst.iter().map(|&i| residuals[i].abs()).collect();
        let cut = select_in_place(&mut abs, worst.len() - cap);
        worst.retain(|&i| residuals[i].abs() >= cut);
        worst.truncate(cap);
    }
    if !worst.is_empty() && points.len() - worst.len() >= MIN_POINTS {
        for &i in &worst {
            keep[i] = false;
        }
        let norm = normalisation(points, Some(&keep));
        ellipsoid = solve(&normal_equations(points, Some(&keep), &norm), model, &norm)?;
    } else {
        worst.clear();
    }

    let calibration = ellipsoid.calibration(model, settings.target);
    let quality = mag_quality(points, &keep, &calibration, worst.len());
    // MotionCal's limit. Points off any ellipsoid (a module moved about without turning, or
    // near iron) can still give a small sphere that "covers" them: this refuses it.
    if quality.fit_error_pct > quality::MAX_FIT_ERROR_PCT {
        return Err(CalibrationError::FitErrorTooLarge {
            fit_error_pct: quality.fit_error_pct,
            max_pct: quality::MAX_FIT_ERROR_PCT,
        });
    }
    Ok(MagFit { calibration, ellipsoid, quality })
}

fn mag_quality(points: &[[f64; 3]], keep: &[bool], cal: &MagCalibration, outliers_removed: usize) -> MagQuality {
    let used = || points.iter().zip(keep).filter(|(_, &k)| k).map(|(p, _)| *p);
    let (mut n, mut sum2) = (0usize, 0.0);
    for p in used() {
        let e = norm3(cal.apply(p)) / cal.target_radius - 1.0;
        sum2 += e * e;
        n += 1;
    }
    MagQuality {
        fit_error_pct: 100.0 * (sum2 / n as f64).sqrt(),
        spread_before_pct: quality::magnitude_spread_pct(used()),
        spread_after_pct: quality::magnitude_spread_pct(used().map(|p| cal.apply(p))),
        coverage_pct: quality::coverage_pct(used().map(|p| cal.apply(p))),
        hard_iron_pct_of_field: 100.0 * norm3(cal.hard_iron) / cal.field_raw,
        points_used: n,
        outliers_removed,
    }
}

#[inline]
fn norm3(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::testkit::seeded_rng::SplitMix64;

    /// A distorted magnetometer: `raw = S · b + h` with `b` the true field.
    pub(crate) struct Distortion {
        pub soft: Matrix3<f64>,
        pub hard: Vector3<f64>,
    }

    /// Random soft iron with axis gains in [1 − 0.2, 1 + 0.2] along random axes (plus a
    /// random rotation, which the calibration cannot and need not undo), hard iron of random
    /// direction and magnitude up to `max_hard` × field.
    pub(crate) fn random_distortion(rng: &mut SplitMix64, field: f64, max_hard: f64) -> Distortion {
        let axes = rng.rotation(std::f64::consts::PI);
        let gains =
            Matrix3::from_diagonal(&Vector3::new(rng.range(0.8, 1.2), rng.range(0.8, 1.2), rng.range(0.8, 1.2)));
        let soft = rng.rotation(0.2) * axes * gains * axes.transpose();
        let hard = Vector3::from(rng.unit_vector()) * field * rng.range(0.0, max_hard);
        Distortion { soft, hard }
    }

    /// `n` raw points over the whole sphere (or the given cap of directions), field `field`,
    /// Gaussian noise σ = `noise` × field per axis added to the true field.
    pub(crate) fn raw_points(
        rng: &mut SplitMix64,
        d: &Distortion,
        field: f64,
        noise: f64,
        n: usize,
        keep_dir: impl Fn([f64; 3]) -> bool,
    ) -> Vec<[f64; 3]> {
        let mut out = Vec::with_capacity(n);
        while out.len() < n {
            let u = rng.unit_vector();
            if !keep_dir(u) {
                continue;
            }
            let b = Vector3::from(u) * field + Vector3::new(rng.normal(), rng.normal(), rng.normal()) * noise * field;
            let r = d.soft * b + d.hard;
            out.push([r[0], r[1], r[2]]);
        }
        out
    }

    #[test]
    fn recovers_hard_and_soft_iron_on_a_covered_sphere() {
        // Issue 4: 500 points, 1 % noise, hard iron up to 2× the field, axes ±20 %:
        // |B| spread after ≤ 1.2 %, hard iron within 1 % of the field. Twenty seeds.
        let field = 48.0; // µT
        let (mut worst_spread, mut worst_hard) = (0.0f64, 0.0f64);
        for seed in 0..20 {
            let mut rng = SplitMix64::new(seed);
            let d = random_distortion(&mut rng, field, 2.0);
            let pts = raw_points(&mut rng, &d, field, 0.01, 500, |_| true);
            let fit =
                calibrate(&pts, &MagSettings { target: TargetRadius::Field(field), ..Default::default() }).unwrap();
            let q = fit.quality;
            assert_eq!(fit.calibration.model, MagModel::General, "seed {seed}");
            assert!(q.spread_after_pct <= 1.2, "seed {seed}: spread after {} %", q.spread_after_pct);
            assert!(q.spread_before_pct > 3.0 * q.spread_after_pct, "seed {seed}: before {} %", q.spread_before_pct);
            let hard_err = (Vector3::from(fit.calibration.hard_iron) - d.hard).norm();
            assert!(hard_err <= 0.01 * field, "seed {seed}: hard iron off by {hard_err} µT");
            worst_spread = worst_spread.max(q.spread_after_pct);
            worst_hard = worst_hard.max(hard_err / field);
            assert!(q.coverage_pct > 95.0, "seed {seed}: {q:?}");
            // The calibrated field of noise-free points is the true field up to a rotation.
            for u in [[1.0, 0.0, 0.0], [0.0, 0.6, 0.8], [-0.48, 0.6, -0.64]] {
                let raw = d.soft * Vector3::from(u) * field + d.hard;
                let m = norm3(fit.calibration.apply([raw[0], raw[1], raw[2]]));
                assert!((m / field - 1.0).abs() < 0.012, "seed {seed}: |B| {m}");
            }
        }
        println!("magnetometer, 20 sensors × 500 points: worst |B| spread after = {worst_spread:.2} %, worst hard-iron error = {:.2} % of the field", 100.0 * worst_hard);
    }

    #[test]
    fn exact_on_noise_free_ellipsoid() {
        let mut rng = SplitMix64::new(42);
        let d = random_distortion(&mut rng, 1.0, 2.0);
        let pts = raw_points(&mut rng, &d, 1.0, 0.0, 200, |_| true);
        let fit = calibrate(&pts, &MagSettings { target: TargetRadius::Unit, ..Default::default() }).unwrap();
        assert!(fit.quality.fit_error_pct < 1e-9);
        assert_eq!(fit.quality.outliers_removed, 0);
        assert!((Vector3::from(fit.calibration.hard_iron) - d.hard).norm() < 1e-9);
        // MR · S is a rotation.
        let mr = Matrix3::from_fn(|r, c| fit.calibration.soft_iron[r][c]);
        let rot = mr * d.soft;
        assert!((rot.transpose() * rot - Matrix3::identity()).norm() < 1e-9);
    }

    #[test]
    fn target_radius_settings() {
        let mut rng = SplitMix64::new(7);
        let d = random_distortion(&mut rng, 30.0, 1.0);
        let pts = raw_points(&mut rng, &d, 30.0, 0.0, 300, |_| true);
        let det = d.soft.determinant().cbrt();
        let fit = calibrate(&pts, &MagSettings::default()).unwrap();
        assert!((fit.calibration.field_raw - 30.0 * det).abs() < 1e-6);
        assert!((norm3(fit.calibration.apply(pts[0])) - 30.0 * det).abs() < 1e-6);
        let unit = calibrate(&pts, &MagSettings { target: TargetRadius::Unit, ..Default::default() }).unwrap();
        assert!((norm3(unit.calibration.apply(pts[0])) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn poor_coverage_picks_constrained_models() {
        let field = 50.0;
        let mut rng = SplitMix64::new(9);
        let d = Distortion {
            soft: Matrix3::from_diagonal(&Vector3::new(1.1, 0.9, 1.0)),
            hard: Vector3::new(20.0, -10.0, 5.0),
        };
        // Upper hemisphere (50 of the 100 cells): axis-aligned.
        let half = raw_points(&mut rng, &d, field, 0.005, 500, |u| u[2] > 0.02);
        let fit = calibrate(&half, &MagSettings::default()).unwrap();
        assert_eq!(fit.calibration.model, MagModel::AxisAligned, "{:?}", fit.quality);
        assert!((Vector3::from(fit.calibration.hard_iron) - d.hard).norm() < 0.02 * field);
        // A bit more than a quarter of the sphere (about 30 cells): sphere. It cannot undo axis
        // gains (on a partial cloud they bias the centre), so this sensor has nearly none.
        let d = Distortion { soft: Matrix3::from_diagonal(&Vector3::new(1.01, 0.99, 1.0)), ..d };
        let quarter = raw_points(&mut rng, &d, field, 0.005, 500, |u| u[2] > 0.02 && u[0] > -0.2);
        let fit = calibrate(&quarter, &MagSettings::default()).unwrap();
        assert_eq!(fit.calibration.model, MagModel::Sphere, "{:?}", fit.quality);
        assert!((Vector3::from(fit.calibration.hard_iron) - d.hard).norm() < 0.02 * field);
    }

    #[test]
    fn outliers_are_removed() {
        let field = 50.0;
        let mut rng = SplitMix64::new(11);
        let d = random_distortion(&mut rng, field, 1.0);
        let mut pts = raw_points(&mut rng, &d, field, 0.01, 500, |_| true);
        for i in (0..500).step_by(50) {
            pts[i] = [pts[i][0] * 1.5, pts[i][1] * 1.5, pts[i][2] * 1.5];
        }
        let fit = calibrate(&pts, &MagSettings { target: TargetRadius::Field(field), ..Default::default() }).unwrap();
        // The ten scaled points, and perhaps a genuine point or two at the tail of the noise.
        assert!((10..=13).contains(&fit.quality.outliers_removed), "{:?}", fit.quality);
        assert!(fit.quality.spread_after_pct < 1.2, "{:?}", fit.quality);
        assert!((Vector3::from(fit.calibration.hard_iron) - d.hard).norm() < 0.01 * field);
    }

    #[test]
    fn degenerate_input_is_a_typed_error() {
        let field = 50.0;
        let mut rng = SplitMix64::new(13);
        let d = random_distortion(&mut rng, field, 1.0);
        let s = MagSettings::default();
        let pts = raw_points(&mut rng, &d, field, 0.01, 20, |_| true);
        assert_eq!(calibrate(&pts, &s).unwrap_err(), CalibrationError::TooFewPoints { got: 20, need: MIN_POINTS });
        let mut pts = raw_points(&mut rng, &d, field, 0.01, 500, |_| true);
        pts[17][1] = f64::NAN;
        assert_eq!(calibrate(&pts, &s).unwrap_err(), CalibrationError::NonFinite { index: 17 });
        // Turned about one axis only: a circle.
        let circle = raw_points(&mut rng, &d, field, 0.01, 500, |u| u[2].abs() < 0.02);
        assert!(matches!(calibrate(&circle, &s).unwrap_err(), CalibrationError::PointsInPlane { .. }));
        // One octant only.
        let octant = raw_points(&mut rng, &d, field, 0.01, 500, |u| u.iter().all(|&v| v > 0.0));
        let e = calibrate(&octant, &s).unwrap_err();
        assert!(matches!(e, CalibrationError::PoorCoverage { .. }), "{e:?}");
        assert!(e.to_string().contains("turn the module"));
        // The same octant, general model forced: still refused.
        let e = calibrate(&octant, &MagSettings { model: Some(MagModel::General), ..s }).unwrap_err();
        assert!(matches!(e, CalibrationError::PoorCoverage { .. }), "{e:?}");
        // Points filling a box (a module moved about without turning, in a varying field).
        let cloud: Vec<[f64; 3]> =
            (0..500).map(|_| [rng.range(-5.0, 5.0), rng.range(-5.0, 5.0), rng.range(-5.0, 5.0)]).collect();
        let e = calibrate(&cloud, &s).unwrap_err();
        assert!(matches!(e, CalibrationError::FitErrorTooLarge { .. }), "{e:?}");
        // All points the same.
        let same = vec![[1.0, 2.0, 3.0]; 100];
        assert!(matches!(calibrate(&same, &s).unwrap_err(), CalibrationError::PointsInPlane { .. }));
    }

    #[test]
    fn one_octant_is_below_every_models_coverage() {
        let mut rng = SplitMix64::new(2);
        let octant = (0..5000).map(|_| rng.unit_vector().map(f64::abs));
        let c = quality::coverage_pct(octant);
        assert!(c > 12.0 && c < MagModel::Sphere.min_coverage_pct(), "one octant covers {c} %");
        assert!(MagModel::ALL.iter().all(|m| m.min_coverage_pct() >= MagModel::Sphere.min_coverage_pct()));
    }
}
