//! `npm run batch -- FOLDER --out OUT [--jobs N]` — every recording in a study's folder (module
//! logs `.BIN`, CSV `.csv`; subfolders included; the files of a Sensor Logger export in one
//! folder are one recording, named after the folder), in parallel over the machine's cores: each
//! module read, fused and analysed for gait, one row per module in `OUT/table.csv`, and a
//! per-file report (`OUT/report.csv`: ok or failed, and why). One bad file never stops the batch;
//! a progress line on stderr. Exit code 0 when every file was read, 1 when any failed (the table
//! holds the others), 2 for usage errors.
//!
//! Per module: samples, duration, rate, missing samples and restarts (the reader,
//! `log::recording`); the default filter (`robust`, 9D with a magnetometer, else `robust_imu`)
//! and the share of samples at rest or with the magnetometer disturbed (`filters`); the gait
//! analysis `npm run gait` runs (`body::gait_analysis`): strides and their mean parameters, or
//! the reason none were found (an arm module has none). Threads of the standard library over a
//! shared queue: the work is CPU-bound Rust, so no Python or process pool is needed.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use wasm_fusion::body::gait_analysis::analyse_gait;
use wasm_fusion::body::gait_events::GaitEventSettings;
use wasm_fusion::filters::registry::run_batch;
use wasm_fusion::filters::{flags, SampleSeries};
use wasm_fusion::json::Json;
use wasm_fusion::log::import::{sensor_logger_csv, text_table::TextTable};
use wasm_fusion::log::recording::{self, ModuleRecording};
use wasm_fusion::orientation::EarthFrame;

const USAGE: &str = "usage: batch FOLDER --out OUT [--jobs N]
  FOLDER: recordings (.BIN module logs, .csv), subfolders included
  OUT: folder for table.csv (one row per module) and report.csv (one row per file: ok or why it failed)
  --jobs N: files processed at once (default: the machine's cores)";

const TABLE_HEADER: &str = "file,module,samples,duration_s,rate_hz,missing_samples,restarts,magnetometer,filter,\
rest_pct,mag_disturbed_pct,gait_segment,gait_placement,strides,cadence_steps_min,stride_time_s,stride_length_m,\
speed_m_s,stance_pct,gait_reason";

fn fail(code: i32, msg: &str) -> ! {
    eprintln!("{msg}");
    std::process::exit(code)
}

/// One recording of the study: a file, or the files of a Sensor Logger export (its folder).
struct Recording {
    /// The file, or the export's folder.
    path: PathBuf,
    files: Vec<PathBuf>,
}

/// A CSV file of a Sensor Logger export (its header, from the first 4 KB).
fn is_sensor_logger_file(path: &Path) -> bool {
    use std::io::Read as _;
    let mut head = Vec::new();
    let read = std::fs::File::open(path).and_then(|f| f.take(4096).read_to_end(&mut head));
    read.is_ok()
        && TextTable::parse(&String::from_utf8_lossy(&head)).is_ok_and(|t| sensor_logger_csv::is_export_table(&t))
}

/// Recordings under `dir` (the caller sorts them).
fn recordings(dir: &Path, out: &mut Vec<Recording>) -> std::io::Result<()> {
    let mut export = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        if path.is_dir() {
            recordings(&path, out)?;
        } else if ext.as_deref() == Some("csv") && is_sensor_logger_file(&path) {
            export.push(path);
        } else if ext.is_some_and(|e| e == "bin" || e == "csv") {
            out.push(Recording { files: vec![path.clone()], path });
        }
    }
    if !export.is_empty() {
        export.sort();
        out.push(Recording { path: dir.to_path_buf(), files: export });
    }
    Ok(())
}

/// A CSV field: quoted when it holds a comma, a quote or a line break.
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// A number as the table writes it: empty when not finite.
fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.6}").trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        String::new()
    }
}

/// `report[key].mean` of the gait report.
fn mean_of(report: &Json, key: &str) -> f64 {
    match report.get(key).and_then(|s| s.get("mean")) {
        Some(Json::Num(v)) => *v,
        _ => f64::NAN,
    }
}

/// One module's row (without the file name).
fn module_row(m: &ModuleRecording) -> Result<String, String> {
    let s = &m.samples;
    let n = m.len();
    let mut row = String::new();
    let module = m.node_id.map_or("-".to_string(), |id| format!("node {id}"));
    let duration_s = if n > 1 { s.t_s[n - 1] - s.t_s[0] } else { 0.0 };
    let has_mag = !s.mag.is_empty();
    let filter = if has_mag { "robust" } else { "robust_imu" };
    let _ = write!(
        row,
        "{},{n},{},{},{},{},{},{filter}",
        field(&module),
        num(duration_s),
        num(m.rate_hz()),
        m.missing_samples,
        m.restarts,
        if has_mag { "yes" } else { "no" }
    );
    let series = SampleSeries::new(&s.t_s, &s.acc_m_s2, &s.gyr_rad_s, &s.mag)?;
    let fused = run_batch(filter, "", &series, EarthFrame::Enu)?;
    let share = |bit: u16| 100.0 * fused.flags.iter().filter(|&&f| f & bit != 0).count() as f64 / n.max(1) as f64;
    let _ = write!(
        row,
        ",{},{}",
        num(share(flags::REST)),
        if has_mag { num(share(flags::MAG_DISTURBED)) } else { String::new() }
    );
    // The gait CLI's analysis (6D, default settings: the placement found from the data).
    let six_d = SampleSeries { mag_ut: &[], ..series };
    match analyse_gait(&six_d, &GaitEventSettings::default()) {
        Ok(a) => {
            let j = a.to_json();
            let text = |k: &str| match j.get(k) {
                Some(Json::Str(s)) => s.clone(),
                _ => String::new(),
            };
            let _ = write!(
                row,
                ",{},{},{},{},{},{},{},{},{}",
                field(&text("segment")),
                field(&text("placement")),
                a.strides.len(),
                num(mean_of(&j, "cadence_steps_min")),
                num(mean_of(&j, "stride_time_s")),
                num(mean_of(&j, "stride_length_m")),
                num(mean_of(&j, "speed_m_s")),
                num(mean_of(&j, "stance_pct")),
                field(a.reason.as_deref().unwrap_or(""))
            );
        }
        // Not analysable as gait (too short, too slow a rate, …): a reason, not a failed file.
        Err(e) => {
            let _ = write!(row, ",,,0,,,,,,{}", field(&e));
        }
    }
    Ok(row)
}

/// Every module's row of one recording, or why it could not be processed.
fn process(r: &Recording) -> Result<Vec<String>, String> {
    let mut files = Vec::with_capacity(r.files.len());
    for p in &r.files {
        let bytes = std::fs::read(p).map_err(|e| format!("{}: {e}", p.display()))?;
        // The name inside the folder: a Sensor Logger file's name says which sensor it holds.
        files.push((p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(), bytes));
    }
    let list: Vec<(&str, &[u8])> = files.iter().map(|(n, b)| (n.as_str(), b.as_slice())).collect();
    let export = r.files != [r.path.clone()];
    let rec = if export { recording::open_files(&list)? } else { recording::open(list[0].1)? };
    rec.modules.iter().map(module_row).collect()
}

struct Outcome {
    rows: Result<Vec<String>, String>,
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut folder, mut out, mut jobs) = (None, None, None);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = Some(PathBuf::from(it.next().unwrap_or_else(|| fail(2, USAGE)))),
            "--jobs" => {
                jobs = Some(
                    it.next()
                        .and_then(|v| v.parse::<usize>().ok())
                        .filter(|&j| j > 0)
                        .unwrap_or_else(|| fail(2, "--jobs needs a whole number ≥ 1")),
                )
            }
            "-h" | "--help" => fail(0, USAGE),
            f if f.starts_with("--") => fail(2, &format!("unknown option {f}\n{USAGE}")),
            f if folder.is_none() => folder = Some(PathBuf::from(f)),
            _ => fail(2, USAGE),
        }
    }
    let (Some(folder), Some(out)) = (folder, out) else { fail(2, USAGE) };
    let mut files = Vec::new();
    recordings(&folder, &mut files).unwrap_or_else(|e| fail(1, &format!("{}: {e}", folder.display())));
    files.sort_by(|a, b| a.path.cmp(&b.path));
    if files.is_empty() {
        fail(1, &format!("{}: no recordings (.BIN, .csv)", folder.display()));
    }
    std::fs::create_dir_all(&out).unwrap_or_else(|e| fail(1, &format!("{}: {e}", out.display())));
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = jobs.unwrap_or(cores).min(files.len());

    // A shared queue (the next index) and a slot per file; the progress line counts finished files.
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let failed = AtomicUsize::new(0);
    let outcomes: Vec<Mutex<Option<Outcome>>> = files.iter().map(|_| Mutex::new(None)).collect();
    let started = std::time::Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(rec) = files.get(i) else { break };
                // A panic in the analysis is a failed file, not a stopped batch.
                let rows = std::panic::catch_unwind(|| process(rec))
                    .unwrap_or_else(|_| Err("internal error while processing the file (please report it)".into()));
                if rows.is_err() {
                    failed.fetch_add(1, Ordering::Relaxed);
                }
                *outcomes[i].lock().unwrap() = Some(Outcome { rows });
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                eprint!(
                    "\rbatch: {d}/{} files, {} failed, {:.1} s ",
                    files.len(),
                    failed.load(Ordering::Relaxed),
                    started.elapsed().as_secs_f64()
                );
            });
        }
    });
    eprintln!();

    let name = |p: &Path| p.strip_prefix(&folder).unwrap_or(p).display().to_string();
    let mut table = format!("{TABLE_HEADER}\n");
    let mut report = String::from("file,status,modules,message\n");
    for (rec, slot) in files.iter().zip(outcomes) {
        let path = &rec.path;
        let outcome = slot.into_inner().unwrap().expect("every file was processed");
        match outcome.rows {
            Ok(rows) => {
                let _ = writeln!(report, "{},ok,{},", field(&name(path)), rows.len());
                for r in rows {
                    let _ = writeln!(table, "{},{r}", field(&name(path)));
                }
            }
            Err(e) => {
                eprintln!("batch: {}: {e}", name(path));
                let _ = writeln!(report, "{},failed,0,{}", field(&name(path)), field(&e));
            }
        }
    }
    let write = |file: &str, text: &str| {
        let p = out.join(file);
        std::fs::write(&p, text).unwrap_or_else(|e| fail(1, &format!("{}: {e}", p.display())));
        p
    };
    let table_path = write("table.csv", &table);
    let report_path = write("report.csv", &report);
    let n_failed = failed.load(Ordering::Relaxed);
    eprintln!(
        "batch: {} files ({} failed) on {jobs} threads in {:.1} s: {}, {}",
        files.len(),
        n_failed,
        started.elapsed().as_secs_f64(),
        table_path.display(),
        report_path.display()
    );
    if n_failed > 0 {
        std::process::exit(1);
    }
}
