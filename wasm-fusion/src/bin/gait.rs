//! `npm run gait -- FILE` — gait events and stride metrics of one foot module, JSON on
//! stdout; `npm run gait -- --left LEFT --right RIGHT` — both feet (one time base);
//! `--toe-walking` first counts strides without heel-first contact too; where the module sits
//! is found from the data, or given: `--placement instep|heel_counter|lateral|foot|shank`
//! (`--shank` = `--placement shank`: heel strike and toe off; foot flat and heel off are not
//! observable there and come out `null`).
//!
//! Never silently empty: a recording without a stride prints its report with `"strides": []`
//! and a `"reason"`, says the reason on stderr and exits with 1; an ambiguous swing direction
//! is said on stderr too (the report carries it in `swing_direction`).
//!
//! A file is a module log (one module), any other tool's file the importers read (docs/interop.md),
//! or CSV with the header `t_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z` (s, m/s², rad/s; columns found
//! by name, others ignored); any mounting of the module on the foot, any rate ≥ 50 Hz. On input that
//! cannot be analysed the message goes to stderr and the exit code is 1 (2 for usage errors).

use std::path::Path;

use wasm_fusion::body::bilateral_gait::combine_feet;
use wasm_fusion::body::foot_placement::Placement;
use wasm_fusion::body::gait_analysis::{analyse_gait, GaitAnalysis};
use wasm_fusion::body::gait_events::GaitEventSettings;
use wasm_fusion::filters::SampleSeries;
use wasm_fusion::json::Json;
use wasm_fusion::log::module_file::{read_module_file, TimeStamps};

const USAGE: &str = "usage:
  gait [--toe-walking] [--placement P | --shank] FILE                        one module
  gait [--toe-walking] [--placement P | --shank] --left LEFT --right RIGHT   both feet, one time base
  --toe-walking: count strides whose foot does not land toes up and leave toes down
  --placement P: instep | heel_counter | lateral | foot | shank (default: found from the data)
  --shank: = --placement shank (Salarian's rules; no foot flat / heel off: null)
exit code 1: an input error, or no stride found (the report says why in \"reason\")
FILE: a module log, another tool's export (docs/interop.md), or CSV with the header
  t_s,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z (s, m/s², rad/s); rate ≥ 50 Hz";

fn fail(code: i32, msg: &str) -> ! {
    eprintln!("{msg}");
    std::process::exit(code)
}

/// Read and analyse one file (a module log, any importer's file, or CSV in the BROAD layout);
/// every problem becomes a message naming the file.
fn analyse_file(path: &Path, settings: &GaitEventSettings) -> Result<GaitAnalysis, String> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| format!("{name}: {e}"))?;
    // Repeated time stamps (a wireless module sent a packet twice) are left out by the gait's time
    // base and counted in its report.
    let m = read_module_file(&name, &bytes, TimeStamps::RepeatsAllowed)?;
    let series = SampleSeries { t_s: &m.t_s, acc_m_s2: &m.acc_m_s2, gyr_rad_s: &m.gyr_rad_s, mag_ut: &[] };
    analyse_gait(&series, settings).map_err(|e| format!("{name}: {e}"))
}

/// Say on stderr what the report of `name` carries that a user must not miss.
fn warn(name: &str, a: &GaitAnalysis) {
    if let Some(r) = &a.swing_direction.reason {
        eprintln!("{name}: {r}");
    }
    for w in &a.warnings {
        eprintln!("{name}: {w}");
    }
    if let Some(r) = &a.reason {
        eprintln!("{name}: no strides: {r}");
    }
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let (mut toe_walking, mut placement) = (false, None);
    while let Some(flag) = args.first() {
        match flag.as_str() {
            "--toe-walking" => toe_walking = true,
            "--shank" => placement = Some(Placement::Shank),
            "--placement" => {
                let name = args.get(1).cloned().unwrap_or_default();
                placement = Some(
                    Placement::parse(&name).unwrap_or_else(|| fail(2, &format!("unknown placement {name:?}\n{USAGE}"))),
                );
                args.remove(0);
            }
            _ => break,
        }
        args.remove(0);
    }
    let base = placement.map_or_else(GaitEventSettings::default, GaitEventSettings::for_placement);
    let settings = GaitEventSettings { heel_first_contact: !toe_walking, ..base };
    let (report, empty) = match args.as_slice() {
        [file] if !file.starts_with("--") => analyse_file(Path::new(file), &settings).map(|a| {
            warn(file, &a);
            (a.to_json(), a.strides.is_empty())
        }),
        [a, left, b, right] if a == "--left" && b == "--right" => {
            analyse_file(Path::new(left), &settings).and_then(|l| {
                let r = analyse_file(Path::new(right), &settings)?;
                warn(left, &l);
                warn(right, &r);
                let json = Json::Obj(vec![
                    ("bilateral".into(), combine_feet(&l.strides, &r.strides).to_json()),
                    ("left".into(), l.to_json()),
                    ("right".into(), r.to_json()),
                ]);
                Ok((json, l.strides.is_empty() || r.strides.is_empty()))
            })
        }
        _ => fail(2, USAGE),
    }
    .unwrap_or_else(|e| fail(1, &e));
    println!("{}", report.pretty());
    if empty {
        std::process::exit(1);
    }
}
