//! `npm run limb -- --limb upper|lower --side left|right --reference-pose FROM-TO
//! [--flexions auto|A-B,C-D,E-F] [--height M] [--facing DEG] [--bvh OUT.bvh] [--sto OUT.sto] [--c3d OUT.c3d] SEG1 SEG2 SEG3` —
//! the nine joint angles of a limb from three module recordings (proximal first), JSON on
//! stdout, for batch processing of a study's recordings.
//!
//! The analysis is `body::limb_report` (shared with the Python package), the Limbs tab's
//! (`body::limb_heading`): each module fused on its own (9D `robust` when the file has
//! magnetometer columns, else 6D `robust_imu`), the hinge-like
//! joints' axes identified from the gyroscopes, the relative heading of adjacent segments from
//! those hinge constraints, the flexion direction settled from the movement. Input: CSV with
//! the header `t_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z[,mag_x,mag_y,mag_z]` (s, m/s², rad/s,
//! µT; columns found by name; `t_s` one clock for the three files), or module logs (`.BIN`;
//! each log's time counts from its first sample, so the modules must start logging together).
//! Bad input: a message naming the file (and the data row) on stderr, exit 1; usage errors
//! exit 2.

use wasm_fusion::body::bvh_export::bvh_text;
// c3dio is a native-only dependency; `cargo test --target wasm32-unknown-unknown` builds every binary.
#[cfg(not(target_arch = "wasm32"))]
use wasm_fusion::body::c3d_export::write_joint_centres_c3d;
use wasm_fusion::body::limb_report::{analyse_limb, FlexionWindows, LimbOptions};
use wasm_fusion::body::opensim_export::segments_sto;
use wasm_fusion::body::segment_chain::{Limb, Side};
use wasm_fusion::json::Json;
use wasm_fusion::log::module_file::{read_module_file, TimeStamps};

const USAGE: &str = "usage:
  limb --limb upper|lower --side left|right --reference-pose FROM-TO [--flexions auto|A-B,C-D,E-F]
       [--height M] [--facing DEG] [--bvh OUT.bvh] [--sto OUT.sto] [--c3d OUT.c3d] SEG1 SEG2 SEG3
  SEG1..3: the modules' recordings, proximal first (arm, forearm, hand; thigh, shank, foot):
  CSV t_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z[,mag_x,mag_y,mag_z] (s, m/s², rad/s, µT) or module logs.
  --reference-pose: seconds of the static reference pose (standing; arm hanging, palm forward).
  --flexions: where each joint flexed alone (typed, or auto to find them): the knee's (elbow's)
              settles its flexion direction; without it the range of motion does. The hinge axes
              are fitted over all the movement after the reference pose (both segments moving).
  --height: body height, m (segment lengths; default 1.75). --facing: direction faced, degrees
            counter-clockwise from east (default 0; the hinge alignment does not need it).
  --bvh, --sto, --c3d: the segments as BVH, as OpenSim's orientation table; the joint centres as
            C3D markers (mm; X anterior, Y left, Z up).";

fn fail(code: i32, msg: &str) -> ! {
    eprintln!("{msg}");
    std::process::exit(code)
}

/// `A-B` in seconds.
fn parse_range(s: &str) -> Option<(f64, f64)> {
    let (a, b) = s.split_once('-')?;
    let (a, b) = (a.trim().parse::<f64>().ok()?, b.trim().parse::<f64>().ok()?);
    (a.is_finite() && b > a).then_some((a, b))
}

struct Options {
    analysis: LimbOptions,
    bvh: Option<String>,
    /// OpenSim orientation table of the segments (`body::opensim_export`).
    sto: Option<String>,
    /// C3D of the joint centres (`body::c3d_export`).
    c3d: Option<String>,
    files: Vec<String>,
}

fn parse_args(args: &[String]) -> Result<Options, String> {
    let (mut limb, mut side, mut reference_s) = (None, None, None);
    let (mut flexions, mut height_m, mut facing_deg, mut bvh, mut sto) = (FlexionWindows::None, 1.75, 0.0, None, None);
    let mut c3d = None;
    let mut files = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--limb" => limb = Some(Limb::parse(value()?).ok_or("--limb is upper or lower")?),
            "--side" => side = Some(Side::parse(value()?).ok_or("--side is left or right")?),
            "--reference-pose" => {
                reference_s = Some(parse_range(value()?).ok_or("--reference-pose is FROM-TO in seconds")?)
            }
            "--flexions" => {
                let v = value()?;
                flexions = if v == "auto" {
                    FlexionWindows::Auto
                } else {
                    let w: Vec<(f64, f64)> = v.split(',').filter_map(parse_range).collect();
                    FlexionWindows::Given(<[_; 3]>::try_from(w).map_err(|_| "--flexions is auto or A-B,C-D,E-F (s)")?)
                }
            }
            "--height" => {
                height_m = value()?.parse().ok().filter(|h| (0.5..2.5).contains(h)).ok_or("--height is 0.5–2.5 m")?
            }
            "--facing" => {
                facing_deg = value()?.parse().ok().filter(|f: &f64| f.is_finite()).ok_or("--facing is degrees")?
            }
            "--bvh" => bvh = Some(value()?.clone()),
            "--sto" => sto = Some(value()?.clone()),
            "--c3d" => c3d = Some(value()?.clone()),
            f if f.starts_with("--") => return Err(format!("unknown option {f}")),
            f => files.push(f.to_string()),
        }
    }
    Ok(Options {
        analysis: LimbOptions {
            limb: limb.ok_or("--limb is required")?,
            side: side.ok_or("--side is required")?,
            reference_s: reference_s.ok_or("--reference-pose is required")?,
            flexions,
            height_m,
            facing_deg,
        },
        bvh,
        sto,
        c3d,
        files: (files.len() == 3).then_some(files).ok_or("three recordings, proximal first")?,
    })
}

fn analyse(o: &Options) -> Result<Json, String> {
    let read = |f: &String| {
        std::fs::read(f).map_err(|e| format!("{f}: {e}")).and_then(|b| read_module_file(f, &b, TimeStamps::Increasing))
    };
    let files = o.files.iter().map(read).collect::<Result<Vec<_>, _>>()?;
    let names = [0, 1, 2].map(|k| o.files[k].as_str());
    let report = analyse_limb(&o.analysis, names, [&files[0], &files[1], &files[2]])?;
    if let Some(out) = &o.bvh {
        let t_s = &report.t_s;
        let dt_s = (t_s[t_s.len() - 1] - t_s[0]) / (t_s.len() - 1) as f64;
        std::fs::write(out, bvh_text(&report.chain, dt_s, &report.segments)).map_err(|e| format!("{out}: {e}"))?;
    }
    if let Some(out) = &o.sto {
        let sto = segments_sto(&report.chain, &report.t_s, &report.segments)?;
        std::fs::write(out, sto).map_err(|e| format!("{out}: {e}"))?;
    }
    if let Some(out) = &o.c3d {
        #[cfg(not(target_arch = "wasm32"))]
        write_joint_centres_c3d(std::path::Path::new(out), &report.chain, &report.t_s, &report.segments)?;
        #[cfg(target_arch = "wasm32")]
        return Err(format!("{out}: C3D is written by the native build only"));
    }
    Ok(report.json)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let options = parse_args(&args).unwrap_or_else(|e| fail(2, &format!("{e}\n{USAGE}")));
    match analyse(&options) {
        Ok(json) => println!("{}", json.compact()),
        Err(e) => fail(1, &e),
    }
}
