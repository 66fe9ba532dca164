//! What the BROAD benchmark compares against: VQF's figures per trial, the kind of motion of a
//! trial, and the split of the shared trials into two cross-validation folds.
//!
//! * The 14 shared trials' figures are the table of `../shared/broad/README.md` (VQF 2.1.2,
//!   online and offline, measured on those files); [`parse_readme_table`] reads it.
//! * The other trials' figures are measured here by `scripts/broad_trials.py` (the `vqf` package
//!   from PyPI run on each converted trial) into `vqf_reference.json`; [`parse_reference_json`]
//!   reads it. On the shared trials that script reproduces the README's figures to 0.01°.

use std::collections::BTreeMap;

use crate::json::Json;

/// VQF's total RMSE on one trial, degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VqfFigures {
    pub online_deg: f64,
    pub offline_deg: f64,
}

/// The rows `| 01_… | VQF | offline VQF | … |` of the README's reference table.
pub fn parse_readme_table(text: &str) -> BTreeMap<String, VqfFigures> {
    let mut out = BTreeMap::new();
    for line in text.lines() {
        let cells: Vec<&str> = line.trim().trim_matches('|').split('|').map(str::trim).collect();
        if cells.len() < 3 || !cells[0].chars().next().is_some_and(|c| c.is_ascii_digit()) {
            continue;
        }
        if let (Ok(online_deg), Ok(offline_deg)) = (cells[1].parse::<f64>(), cells[2].parse::<f64>()) {
            out.insert(cells[0].to_string(), VqfFigures { online_deg, offline_deg });
        }
    }
    out
}

/// `{"trial": {"vqf": …, "vqf_offline": …}}` as written by `scripts/broad_trials.py`.
pub fn parse_reference_json(text: &str) -> Result<BTreeMap<String, VqfFigures>, String> {
    let Json::Obj(trials) = Json::parse(text)? else { return Err("reference: not a JSON object".into()) };
    let mut out = BTreeMap::new();
    for (name, v) in trials {
        let get = |k: &str| v.get(k).and_then(Json::as_f64).ok_or_else(|| format!("reference: {name} has no {k}"));
        out.insert(name.clone(), VqfFigures { online_deg: get("vqf")?, offline_deg: get("vqf_offline")? });
    }
    Ok(out)
}

/// The kind of motion of a trial, from its name: `09_undisturbed_fast_rotation_with_breaks_B`
/// → `fast rotation with breaks`, `32_disturbed_attached_magnet_1cm` → `attached magnet`.
pub fn trial_kind(name: &str) -> String {
    let words: Vec<&str> = name.split('_').skip(1).collect();
    let words = match words.first() {
        Some(&"undisturbed") | Some(&"disturbed") => &words[1..],
        _ => &words[..],
    };
    let last = words.last().copied().unwrap_or("");
    // The variant (A, B, …, a distance such as 1cm or a duration such as 240s) is not a kind.
    let variant = last.len() == 1 && last.chars().all(|c| c.is_ascii_uppercase())
        || last.ends_with("cm")
        || last.ends_with('s') && last[..last.len() - 1].chars().all(|c| c.is_ascii_digit());
    let words = if variant && words.len() > 1 { &words[..words.len() - 1] } else { words };
    words.join(" ")
}

/// The two halves of the shared trials for cross-validation: one trial of each pair of the
/// same kind of motion on each side, and the breaks / no breaks variants spread over both.
pub const CV_FOLDS: [[&str; 7]; 2] = [
    [
        "01_undisturbed_slow_rotation_A",
        "09_undisturbed_fast_rotation_with_breaks_B",
        "10_undisturbed_slow_translation_A",
        "18_undisturbed_fast_translation_with_breaks_B",
        "24_disturbed_tapping_A",
        "28_disturbed_stationary_magnet_A",
        "35_disturbed_attached_magnet_4cm",
    ],
    [
        "04_undisturbed_slow_rotation_with_breaks_A",
        "06_undisturbed_fast_rotation_A",
        "14_undisturbed_slow_translation_with_breaks_B",
        "15_undisturbed_fast_translation_A",
        "26_disturbed_phone_vibration_A",
        "30_disturbed_stationary_magnet_C",
        "32_disturbed_attached_magnet_1cm",
    ],
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_leave_out_the_variant() {
        assert_eq!(trial_kind("09_undisturbed_fast_rotation_with_breaks_B"), "fast rotation with breaks");
        assert_eq!(trial_kind("32_disturbed_attached_magnet_1cm"), "attached magnet");
        assert_eq!(trial_kind("26_disturbed_phone_vibration_A"), "phone vibration");
        assert_eq!(trial_kind("22_undisturbed_fast_combined_240s"), "fast combined");
        assert_eq!(trial_kind("21_undisturbed_fast_combined"), "fast combined");
        assert_eq!(trial_kind("39_disturbed_mixed"), "mixed");
    }

    #[test]
    fn the_readme_table_and_the_json_give_the_figures() {
        let md = "| trial | VQF | offline |\n|---|---|---|\n| 01_undisturbed_slow_rotation_A | 1.99 | 3.37 | 3.26 |\n\
                  | **mean of these 14** | **2.35** | **2.09** |\n";
        let t = parse_readme_table(md);
        assert_eq!(t.len(), 1);
        assert_eq!(t["01_undisturbed_slow_rotation_A"], VqfFigures { online_deg: 1.99, offline_deg: 3.37 });
        let j = parse_reference_json(r#"{"02_x_B": {"vqf": 1.5, "vqf_offline": 1.0}}"#).unwrap();
        assert_eq!(j["02_x_B"], VqfFigures { online_deg: 1.5, offline_deg: 1.0 });
        assert!(parse_reference_json(r#"{"02_x_B": {"vqf": 1.5}}"#).is_err());
    }

    #[test]
    fn the_folds_split_the_fourteen_trials() {
        let mut all: Vec<&str> = CV_FOLDS.iter().flatten().copied().collect();
        all.sort();
        all.dedup();
        assert_eq!(all.len(), 14);
        for fold in CV_FOLDS {
            let mut kinds: Vec<String> = fold.iter().map(|t| trial_kind(t).replace(" with breaks", "")).collect();
            kinds.dedup();
            assert_eq!(kinds.len(), 7, "one of each pair per fold: {kinds:?}");
        }
    }
}
