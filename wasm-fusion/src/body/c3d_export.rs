//! C3D export of a limb session's joint centres (`npm run limb -- … --c3d OUT.c3d`), written by
//! the c3dio crate: one marker per joint and one at the distal end (`right_shoulder`,
//! `right_elbow`, `right_wrist`, `right_hand_end`; `…_hip`, `…_knee`, `…_ankle`, `…_toe`), mm,
//! at the session's rate, from the segment chain's forward kinematics (`SegmentChain::
//! joint_positions`). Axes: C3D's usual laboratory frame, X anterior, Y left, Z up (the body frame
//! x anterior, y up, z right turned about x; the floor at Z = 0). Native only: c3dio writes to a
//! file path and has no in-memory writer, so the browser cannot use it.

use std::path::Path;

use c3dio::{C3d, MarkerPoint};
use grid::Grid;

use super::segment_chain::{Limb, SegmentChain, Side};
use crate::orientation::Orientation;

/// The markers' names, proximal first.
pub fn marker_labels(chain: &SegmentChain) -> [String; 4] {
    let side = match chain.side {
        Side::Left => "left",
        Side::Right => "right",
    };
    let [a, b, c] = chain.limb.joint_names();
    let end = match chain.limb {
        Limb::Upper => "hand_end",
        Limb::Lower => "toe",
    };
    [a, b, c, end].map(|n| format!("{side}_{n}"))
}

/// Write the joint centres of every frame (`segment_to_body`, one per `t_s`, on a uniform grid).
pub fn write_joint_centres_c3d(
    path: &Path,
    chain: &SegmentChain,
    t_s: &[f64],
    segment_to_body: &[[Orientation; 3]],
) -> Result<(), String> {
    let n = segment_to_body.len();
    if n < 2 || t_s.len() != n {
        return Err(format!("C3D: {n} frames and {} times; at least two frames are needed", t_s.len()));
    }
    // The header counts frames in 16 bits (c3dio's first/last frame).
    if n > usize::from(u16::MAX) {
        return Err(format!(
            "C3D: {n} frames; the format's header holds at most {} (export a shorter stretch)",
            u16::MAX
        ));
    }
    if !path.extension().is_some_and(|e| e.eq_ignore_ascii_case("c3d")) {
        return Err(format!("{}: a C3D file's name ends in .c3d", path.display()));
    }
    let rate_hz = (n - 1) as f64 / (t_s[n - 1] - t_s[0]);
    let mut points = Grid::new(n, 4);
    for (f, segments) in segment_to_body.iter().enumerate() {
        for (k, p) in chain.joint_positions(segments).iter().enumerate() {
            // Body frame (x anterior, y up, z right) → laboratory (X anterior, Y left, Z up), mm.
            let lab_mm = [p.x, -p.z, p.y].map(|v| (v * 1000.0) as f32);
            points[(f, k)] = MarkerPoint { point: lab_mm, residual: 0.0, cameras: [false; 7] };
        }
    }
    let mut c3d = C3d::new();
    // c3dio writes the parameters of each part into its group and expects the groups to exist.
    for (group, about) in [
        ("POINT", "3-D point data"),
        ("ANALOG", "analog data"),
        ("FORCE_PLATFORM", "force platforms"),
        ("EVENT", "events"),
        ("EVENT_CONTEXT", "event contexts"),
        ("MANUFACTURER", "the software that wrote the file"),
        ("SEG", "segment (display) settings"),
    ] {
        c3d.parameters.insert_group(group, about.to_string());
    }
    c3d.points.points = points;
    c3d.points.labels = marker_labels(chain).to_vec();
    c3d.points.descriptions = chain.limb.joint_names().iter().map(|j| format!("{j} centre")).collect();
    c3d.points.descriptions.push("distal end of the last segment".into());
    c3d.points.units = ['m', 'm', ' ', ' '];
    c3d.points.frame_rate = rate_hz as f32;
    c3d.points.scale_factor = 1.0; // with DataFormat::Float, written as -1: float data
    c3d.points.first_frame = 1;
    c3d.points.last_frame = n as u16;
    c3d.write_path(path.to_path_buf()).map_err(|e| format!("{}: {e:?}", path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    //! Refusals here; the file itself is read back by an independent reader (the `c3d` package)
    //! in the Python tests.
    use super::*;

    #[test]
    fn refuses_what_the_format_or_the_name_cannot_hold() {
        let chain = SegmentChain::from_height(Limb::Lower, Side::Right, 1.75);
        let id = Orientation::identity();
        let dir = std::env::temp_dir();
        let e = write_joint_centres_c3d(&dir.join("x.c3d"), &chain, &[0.0], &[[id; 3]]).unwrap_err();
        assert!(e.contains("at least two frames"), "{e}");
        let e = write_joint_centres_c3d(&dir.join("x.csv"), &chain, &[0.0, 0.01], &[[id; 3]; 2]).unwrap_err();
        assert!(e.contains("ends in .c3d"), "{e}");
        let n = 70_000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let e = write_joint_centres_c3d(&dir.join("x.c3d"), &chain, &t, &vec![[id; 3]; n]).unwrap_err();
        assert!(e.contains("at most 65535"), "{e}");
        assert_eq!(marker_labels(&chain), ["right_hip", "right_knee", "right_ankle", "right_toe"]);
    }
}
