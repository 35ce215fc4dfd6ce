//! The report's "After bundle adjustment" section: the bundle adjustment variants' errors
//! before and after per starting method, their iterations and final costs, and the paper's
//! question asked again on the adjusted reconstructions.

use std::fmt::Write as _;

use trilab::experiments::claims::{Finding, Results, RowOutcome};
use trilab::experiments::comparison::Comparison;
use trilab::experiments::{
    AdjustmentMeasure, AdjustmentRow, ExperimentResult, Preset, Reproduction, adjusted_id,
    adjustment_values, is_adjusted,
};

use super::findings::{claim_verdict, effect, finding_label, seeds_cell, with_interval};

fn number(value: Option<f64>) -> String {
    value.map_or("-".to_owned(), |v| format!("{v:.4}"))
}

/// The configuration whose numbers the section shows: the rig, or every run of a scene.
fn configuration(result: &ExperimentResult) -> Option<&str> {
    result.configurations.last().map(String::as_str)
}

/// The median of the known values.
fn median(values: &[Option<f64>]) -> Option<f64> {
    let mut known: Vec<f64> = values.iter().flatten().copied().collect();
    known.sort_by(f64::total_cmp);
    let n = known.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(known[n / 2]),
        _ => Some((known[n / 2 - 1] + known[n / 2]) / 2.0),
    }
}

/// Per method of one variant: the mean and median errors before and after, the runs the
/// adjustment (or its evaluation) failed, the median iterations and final cost.
fn method_rows(out: &mut String, preset: &Preset, result: &ExperimentResult) {
    let Some(configuration) = configuration(result) else {
        return;
    };
    let series = |method: &str| {
        result
            .series
            .iter()
            .find(|s| s.configuration == configuration && s.method == method)
    };
    for method in result
        .methods
        .iter()
        .filter(|m| series(&adjusted_id(m)).is_some())
    {
        let (Some(before), Some(after)) = (series(method), series(&adjusted_id(method))) else {
            continue;
        };
        let iterations = adjustment_values(
            result,
            configuration,
            &after.method,
            AdjustmentMeasure::Iterations,
        );
        let cost = adjustment_values(
            result,
            configuration,
            &after.method,
            AdjustmentMeasure::FinalCost,
        );
        let _ = writeln!(
            out,
            "| {} | {method} | {} | {} | {} | {} | {} | {} | {} |",
            preset.id,
            number(before.statistics.mean),
            number(after.statistics.mean),
            number(before.statistics.median),
            number(after.statistics.median),
            after.statistics.failures,
            number(median(&iterations)),
            number(median(&cost)),
        );
    }
}

fn convergence_effect(c: &Comparison) -> String {
    format!(
        "mean {}, median {}, n = {}",
        with_interval(c.mean, c.mean_interval.low, c.mean_interval.high),
        with_interval(c.median, c.median_interval.low, c.median_interval.high),
        c.pairing.shared
    )
}

fn convergence_seeds(row: &AdjustmentRow, seeds: usize) -> String {
    let stability = if row.stable { "" } else { ", unstable" };
    format!("{}/{seeds}{stability}", row.agreeing)
}

/// The variants whose stable finding is `finding`, and those without a stable finding.
fn partition<'a>(
    rows: impl Iterator<Item = (&'a str, bool, Finding)> + Clone,
    finding: Finding,
) -> Vec<String> {
    rows.filter(|(_, stable, f)| *stable && *f == finding)
        .map(|(p, _, _)| format!("`{p}`"))
        .collect()
}

fn list(names: &[String]) -> String {
    if names.is_empty() {
        "none".to_owned()
    } else {
        names.join(", ")
    }
}

/// The sentence counting the stable findings of some rows.
fn answer<'a>(rows: impl Iterator<Item = (&'a str, bool, Finding)> + Clone) -> [String; 4] {
    let unstable: Vec<String> = rows
        .clone()
        .filter(|(_, stable, f)| {
            !stable || matches!(f, Finding::Inconclusive | Finding::Degenerate)
        })
        .map(|(p, _, _)| format!("`{p}`"))
        .collect();
    [
        list(&partition(rows.clone(), Finding::FirstBetter)),
        list(&partition(rows.clone(), Finding::Equivalent)),
        list(&partition(rows, Finding::SecondBetter)),
        list(&unstable),
    ]
}

/// The section; empty without bundle adjustment variants.
pub fn after_bundle_adjustment(
    presets: &[Preset],
    results: &Results,
    reproduction: &Reproduction,
) -> String {
    let variants: Vec<&Preset> = presets.iter().filter(|p| is_adjusted(p)).collect();
    if variants.is_empty() {
        return String::new();
    }
    let seeds = reproduction.seeds.len();
    let first_seed = reproduction.seeds[0];
    let mut out = String::new();
    let _ = write!(
        out,
        "\n## After bundle adjustment\n\n\
         The paper compares triangulation methods on cameras estimated from the same \
         correspondences, and stops there; a structure-from-motion pipeline would then \
         bundle-adjust. The variants below (`-ba`) take the runs of figs 8, 11, 13 and 14 (and \
         of the other real scenes), then refine the estimated cameras and each method's points \
         together: Levenberg-Marquardt on the squared reprojection errors (no robust loss), \
         camera 0's pose and the distance between the centres of cameras 0 and 1 fixed (the \
         gauge), intrinsics fixed, at most 100 iterations (docs/sfm.md). The adjustment started \
         from method `m`'s points is the series `m+ba`; its points are evaluated as the \
         method's own are (similarity alignment onto the truth). The runs before adjustment \
         are those of the base presets, so the paper's claims are measured there only.\n\n\
         ### Errors before and after, per starting method (seed {first_seed})\n\n\
         Errors in the units of the ground truth over the runs of the variant's configuration; \
         `failed after`: runs whose adjustment, or its evaluation, failed (or whose method left \
         a point untriangulated); iterations and final cost (sum of squared reprojection \
         errors, px^2) are medians over the runs.\n\n\
         | preset | method | mean before | mean after | median before | median after | failed after | iterations | final cost |\n\
         |---|---|---|---|---|---|---|---|---|\n"
    );
    for preset in &variants {
        if let Some(result) = results.get(&(preset.id.clone(), first_seed)) {
            method_rows(&mut out, preset, result);
        }
    }
    for claim in &reproduction.after_bundle_adjustment {
        let _ = write!(
            out,
            "\n### {}\n\n{}\n\n{}.\n\n| preset | configuration | A vs B | trilab's effect (seed {first_seed}) | seeds agreeing | finding |\n|---|---|---|---|---|---|\n",
            claim.claim.id,
            claim.claim.statement,
            claim_verdict(claim)
        );
        for row in &claim.rows {
            let c = &row.contrast;
            let _ = writeln!(
                out,
                "| {} | {} | {} vs {} | {} | {} | {} |",
                c.preset,
                c.configuration,
                c.first,
                c.second,
                effect(row),
                seeds_cell(row, seeds),
                finding_label(row.finding, &c.first, &c.second)
            );
        }
    }
    let _ = write!(
        out,
        "\n### Convergence: from mid-point's points or from L2's\n\n\
         The adjustment started from mid-point's points against the one started from L2's, \
         paired run by run, on the cost it ended at and on the iterations (linear solves) it \
         took; lower is better, judged as the errors are (relative differences, bootstrap \
         intervals, Wilcoxon test Holm-corrected over these rows of each seed, +-2 % \
         equivalence margin, {seeds} seeds).\n\n\
         | preset | measure | median from midpoint | median from l2 | midpoint+ba vs l2+ba (seed {first_seed}) | seeds agreeing | finding |\n\
         |---|---|---|---|---|---|---|\n"
    );
    for row in &reproduction.adjustment_convergence {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} |",
            row.preset,
            row.measure.id(),
            number(row.first_median),
            number(row.second_median),
            convergence_effect(&row.comparison),
            convergence_seeds(row, seeds),
            finding_label(row.finding, &row.first, &row.second)
        );
    }
    out.push_str(&verdicts(reproduction));
    out
}

/// A row's preset, stability and finding.
fn key(row: &RowOutcome) -> (&str, bool, Finding) {
    (row.contrast.preset.as_str(), row.stable, row.finding)
}

/// The answers, counted from the stable findings above.
fn verdicts(reproduction: &Reproduction) -> String {
    let claim = |id: &str| {
        reproduction
            .after_bundle_adjustment
            .iter()
            .find(|c| c.claim.id == id)
    };
    let mut out = String::from("\n### The answers\n\n");
    if let Some(after) = claim(trilab::experiments::AFTER_ADJUSTMENT_CLAIM) {
        let [better, equivalent, worse, neither] = answer(after.rows.iter().map(key));
        let _ = writeln!(
            out,
            "- **Does mid-point still beat L2 after bundle adjustment?** Of {} variants, \
             mid-point stays stably better in {better}; the two starts end stably equivalent \
             (the choice stops mattering) in {equivalent}; L2 is stably better in {worse}; no \
             stable finding in {neither}.",
            after.rows.len()
        );
    }
    if let Some(improves) = claim(trilab::experiments::ADJUSTMENT_IMPROVES_CLAIM) {
        for method in ["midpoint", "l2"] {
            let rows = improves
                .rows
                .iter()
                .filter(|r| r.contrast.second == method)
                .map(key);
            let [better, equivalent, worse, neither] = answer(rows);
            let _ = writeln!(
                out,
                "- **Does the adjustment lower {method}'s errors?** Stably lower in {better}; \
                 stably equivalent in {equivalent}; stably higher in {worse}; no stable finding \
                 in {neither}."
            );
        }
    }
    for (measure, question) in [
        (
            AdjustmentMeasure::Iterations,
            "Does the adjustment converge faster from mid-point's points?",
        ),
        (
            AdjustmentMeasure::FinalCost,
            "Does it reach a lower minimum from mid-point's points?",
        ),
    ] {
        let rows = reproduction
            .adjustment_convergence
            .iter()
            .filter(|r| r.measure == measure)
            .map(|r| (r.preset.as_str(), r.stable, r.finding));
        let [better, equivalent, worse, neither] = answer(rows);
        let _ = writeln!(
            out,
            "- **{question}** From mid-point stably lower in {better}; stably equivalent in \
             {equivalent}; from L2 stably lower in {worse}; no stable finding in {neither}."
        );
    }
    out
}
