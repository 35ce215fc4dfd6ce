//! `results.md`: every preset's numbers for the first seed (means, medians, 10 % and 90 %
//! quantiles, failures, the best method on the shared trials), and the first runs of
//! figs 7 and 10.

use std::fmt::Write as _;

use trilab::experiments::ranking::rankings;
use trilab::experiments::{
    ALL_SUBSETS, ExperimentResult, Preset, Series, ToldNoise, UncertaintyPose,
};
pub use trilab::io::report_page::quantile;

/// The successful values of a series, sorted.
pub fn sorted_values(series: &Series) -> Vec<f64> {
    let mut values: Vec<f64> = series
        .values
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    values.sort_by(f64::total_cmp);
    values
}

fn number(value: Option<f64>) -> String {
    value.map_or("-".to_owned(), |v| format!("{v:.4e}"))
}

/// The tables of one preset's result.
pub fn preset_tables(preset: &Preset, result: &ExperimentResult, seed: u64) -> String {
    let mut out = String::new();
    let _ = write!(
        out,
        "\n## `{}` (fig. {}{})\n\n{}\n\nUnit: {}; {}; seed {seed}.\n\n",
        preset.id,
        preset.figure,
        if preset.paper { "" } else { ", extra variant" },
        preset.caption,
        result.unit,
        result.level_label
    );
    if let Some(told) = result.series.iter().find_map(|s| s.told.as_ref()) {
        let _ = writeln!(out, "{}\n", told_sentence(told));
    }
    if preset.figure_name == "scene" {
        out.push_str("(a drawing of the scene: its numbers are those of the runs presets)\n");
        return out;
    }
    if preset.figure_name == "runs" {
        out.push_str(&runs_table(result));
        return out;
    }
    let methods = &result.methods;
    let header = |out: &mut String, extra: &str| {
        let _ = writeln!(
            out,
            "| configuration | level | {} |{extra}",
            methods.join(" | ")
        );
        let _ = writeln!(
            out,
            "|---|---|{}{}",
            "---|".repeat(methods.len()),
            if extra.is_empty() { "" } else { "---|---|---|" }
        );
    };
    let ranked = rankings(result, &[]);
    out.push_str(
        "Mean on the trials every method got through; `best` has the lowest such mean, \
         `decisive` when its paired lead over every other method exceeds 2 standard errors, \
         `shared` counts those trials.\n\n",
    );
    header(&mut out, " best | decisive | shared |");
    for ranking in &ranked {
        let cells: Vec<String> = methods.iter().map(|m| number(ranking.mean(m))).collect();
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} |",
            ranking.configuration,
            ranking.level,
            cells.join(" | "),
            ranking.best,
            if ranking.is_decisive() { "yes" } else { "no" },
            ranking.shared
        );
    }
    out.push_str("\nMedian [10 %, 90 % quantiles] over each method's successful trials:\n\n");
    header(&mut out, "");
    let mut failures = Vec::new();
    for (configuration, level, group) in groups(result) {
        let cells: Vec<String> = group
            .iter()
            .map(|s| {
                let sorted = sorted_values(s);
                format!(
                    "{} [{}, {}]",
                    number(quantile(&sorted, 0.5)),
                    number(quantile(&sorted, 0.1)),
                    number(quantile(&sorted, 0.9))
                )
            })
            .collect();
        let _ = writeln!(out, "| {configuration} | {level} | {} |", cells.join(" | "));
        for s in &group {
            if s.statistics.failures > 0 {
                failures.push(format!(
                    "{} {configuration} level {level}: {} of {}",
                    s.method,
                    s.statistics.failures,
                    s.values.len()
                ));
            }
        }
    }
    if failures.is_empty() {
        out.push_str("\nFailed trials: none.\n");
    } else {
        let _ = writeln!(out, "\nFailed trials: {}.", failures.join("; "));
    }
    out.push_str(&certified_sentence(result));
    out
}

/// The `l2` points of a reconstruction with a proof of global optimality, per level (a
/// real scene: over every subset), as a sentence; empty for other results.
fn certified_sentence(result: &ExperimentResult) -> String {
    let real = matches!(
        result.spec,
        trilab::experiments::ExperimentSpec::RealReconstruction(_)
    );
    let cells: Vec<String> = result
        .series
        .iter()
        .filter(|s| !real || s.configuration == ALL_SUBSETS)
        .filter_map(|s| {
            let c = s.certified?;
            let place = if real {
                "every subset".to_owned()
            } else {
                format!("`{}`, {} {}", s.configuration, result.level_label, s.level)
            };
            Some(format!(
                "{place}: {} of {}{}",
                c.certified,
                c.points,
                c.fraction
                    .map_or(String::new(), |f| format!(" ({:.1} %)", 100.0 * f))
            ))
        })
        .collect();
    if cells.is_empty() {
        return String::new();
    }
    format!(
        "\nL2 points proven the global optimum (`certified`, or `exact` for two views): {}.\n",
        cells.join("; ")
    )
}

/// The series of a result grouped by (configuration, level), in order.
fn groups(result: &ExperimentResult) -> Vec<(String, f64, Vec<&Series>)> {
    let mut out: Vec<(String, f64, Vec<&Series>)> = Vec::new();
    for s in &result.series {
        match out.last_mut() {
            Some((c, l, group)) if *c == s.configuration && *l == s.level => group.push(s),
            _ => out.push((s.configuration.clone(), s.level, vec![s])),
        }
    }
    out
}

/// Figs 7 and 10: the mean and standard deviation of every method's point errors in the
/// first runs.
fn runs_table(result: &ExperimentResult) -> String {
    let shown = match &result.spec {
        trilab::experiments::ExperimentSpec::SyntheticReconstruction(s) => s.runs_shown,
        _ => 0,
    };
    let mut out = format!(
        "Mean +- standard deviation of the point errors of runs 1 to {shown} (`failed`: the \
         run failed for the method).\n\n| run | {} |\n|---|{}\n",
        result.methods.join(" | "),
        "---|".repeat(result.methods.len())
    );
    for run in 0..shown {
        let cells: Vec<String> = result
            .methods
            .iter()
            .map(|m| {
                let summary = result
                    .series
                    .iter()
                    .find(|s| s.method == *m)
                    .and_then(|s| s.runs.get(run));
                match summary.map(|r| (r.value(), r.statistics.std)) {
                    Some((Some(mean), std)) => {
                        format!(
                            "{mean:.4} +- {}",
                            std.map_or("-".into(), |s| format!("{s:.4}"))
                        )
                    }
                    _ => "failed".to_owned(),
                }
            })
            .collect();
        let _ = writeln!(out, "| {} | {} |", run + 1, cells.join(" | "));
    }
    out
}

/// What the `uncertainty` series of a reconstruction was told, as a sentence.
fn told_sentence(told: &ToldNoise) -> String {
    let poses = match told.pose {
        UncertaintyPose::Exact => "exact camera poses".to_owned(),
        UncertaintyPose::Calibrated => {
            let cameras: Vec<String> = told
                .cameras
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    format!(
                        "camera {i} {:.3e} units and {:.3e} deg",
                        s.position_sigma, s.rotation_sigma_deg
                    )
                })
                .collect();
            format!(
                "per-axis pose sigmas calibrated on {} pilot runs: {}",
                told.pilot_runs,
                cameras.join(", ")
            )
        }
    };
    format!(
        "The `uncertainty` method was told {} px pixel noise and {poses}.",
        told.pixel_sigma_px
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_as_numpy_does() {
        // numpy.quantile([1, 2, 4, 8], [0.1, 0.5, 0.9]) = [1.3, 3.0, 6.8].
        let sorted = [1.0, 2.0, 4.0, 8.0];
        let q = |p| quantile(&sorted, p).unwrap();
        assert!((q(0.1) - 1.3).abs() < 1e-12);
        assert_eq!(q(0.5), 3.0);
        assert!((q(0.9) - 6.8).abs() < 1e-12);
        assert_eq!(quantile(&[], 0.5), None);
        assert_eq!(quantile(&[2.0], 0.9), Some(2.0));
    }
}
