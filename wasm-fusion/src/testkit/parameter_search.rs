//! Choosing filter settings on training data: a coordinate search over a few settings, each
//! with a short list of candidate values, for the cross-validation of `bench_accuracy --cv`.
//!
//! Starting from the given values, each setting in turn is set to the candidate that gives the
//! lowest cost with the others held; rounds repeat until nothing changes (or `rounds` runs
//! out). Every evaluated combination is remembered, so a revisited one costs nothing.

use std::collections::HashMap;

/// One setting and its candidate values (`key` as in the filter's `key=value` settings).
#[derive(Clone, Debug)]
pub struct Axis {
    pub key: &'static str,
    pub values: Vec<f64>,
}

/// The settings text of one combination (`index[i]` picks `axes[i].values`).
pub fn settings_text(axes: &[Axis], index: &[usize]) -> String {
    axes.iter().zip(index).map(|(a, &i)| format!("{}={}", a.key, a.values[i])).collect::<Vec<_>>().join(";")
}

/// Result of a search.
#[derive(Clone, Debug)]
pub struct SearchResult {
    pub settings: String,
    pub cost: f64,
    /// Distinct combinations evaluated.
    pub evaluations: usize,
}

/// Coordinate search from `start` (an index per axis) minimising `cost(settings_text)`.
pub fn coordinate_search(
    axes: &[Axis],
    start: &[usize],
    rounds: usize,
    mut cost: impl FnMut(&str) -> f64,
) -> SearchResult {
    let mut seen: HashMap<String, f64> = HashMap::new();
    let mut eval = |index: &[usize], seen: &mut HashMap<String, f64>| {
        let text = settings_text(axes, index);
        *seen.entry(text.clone()).or_insert_with(|| cost(&text))
    };
    let mut index = start.to_vec();
    let mut best = eval(&index, &mut seen);
    for _ in 0..rounds {
        let mut changed = false;
        for a in 0..axes.len() {
            for v in 0..axes[a].values.len() {
                if v == index[a] {
                    continue;
                }
                let mut candidate = index.clone();
                candidate[a] = v;
                let c = eval(&candidate, &mut seen);
                if c < best {
                    (best, index, changed) = (c, candidate, true);
                }
            }
        }
        if !changed {
            break;
        }
    }
    SearchResult { settings: settings_text(axes, &index), cost: best, evaluations: seen.len() }
}

/// The training cost of a candidate: the mean total RMSE plus the mean amount by which a trial
/// is worse than the reference filter on it, degrees (the targets ask for both a low mean and
/// no trial worse than the reference).
pub fn cost_against_reference(errors_deg: &[f64], reference_deg: &[f64]) -> f64 {
    let n = errors_deg.len() as f64;
    let mean = errors_deg.iter().sum::<f64>() / n;
    let worse = errors_deg.iter().zip(reference_deg).map(|(e, r)| (e - r).max(0.0)).sum::<f64>() / n;
    mean + worse
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_minimum_of_a_separable_bowl_and_remembers_evaluations() {
        let axes =
            [Axis { key: "a", values: vec![1.0, 2.0, 3.0, 4.0] }, Axis { key: "b", values: vec![0.1, 0.2, 0.3] }];
        let mut calls = 0;
        let r = coordinate_search(&axes, &[0, 0], 5, |text| {
            calls += 1;
            let v: Vec<f64> = text.split(';').map(|kv| kv.split_once('=').unwrap().1.parse().unwrap()).collect();
            (v[0] - 3.0).powi(2) + (v[1] - 0.2).powi(2)
        });
        assert_eq!(r.settings, "a=3;b=0.2");
        assert!(r.cost.abs() < 1e-12);
        assert_eq!(r.evaluations, calls);
        assert!(calls < 4 * 3 + 4, "{calls} evaluations");
    }

    #[test]
    fn cost_counts_the_mean_and_what_is_worse_than_the_reference() {
        assert!((cost_against_reference(&[1.0, 3.0], &[2.0, 2.0]) - (2.0 + 0.5)).abs() < 1e-12);
        assert!((cost_against_reference(&[1.0, 1.0], &[2.0, 2.0]) - 1.0).abs() < 1e-12);
    }
}
