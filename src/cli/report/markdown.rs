//! `docs/reproduction.md`: the report's prose around the measured claims. Every number
//! comes from the run; the templates only say what was measured and how it is judged.

use std::fmt::Write as _;

use trilab::experiments::claims::{
    CHANCE_ANGLE_ERROR_DEG, ClaimOutcome, EVERY_OTHER, Finding, PoseMeasure, PoseTertile, Results,
    RowOutcome, STABLE_SEEDS, tertile_range,
};
use trilab::experiments::comparison::{
    BOOTSTRAP_RESAMPLES, Comparison, EQUIVALENCE_MARGIN, SIGNIFICANCE,
};
use trilab::experiments::{
    ALL_SUBSETS, BEATEN_RELATIVE_DECREASE, Certified, FAR_FACTOR, Preset, Reproduction,
};
use trilab::triangulation::Method;

fn percent(value: f64) -> String {
    format!("{:+.1} %", 100.0 * value)
}

/// `+3.1 % [+1.2, +5.0]`.
fn with_interval(value: f64, low: f64, high: f64) -> String {
    format!(
        "{} [{:+.1}, {:+.1}]",
        percent(value),
        100.0 * low,
        100.0 * high
    )
}

fn finding_label(finding: Finding, first: &str, second: &str) -> String {
    match finding {
        Finding::FirstBetter if second == EVERY_OTHER => format!("{first} best"),
        Finding::FirstBetter => format!("{first} better"),
        Finding::SecondBetter if second == EVERY_OTHER => format!("{first} beaten"),
        Finding::SecondBetter => format!("{second} better"),
        Finding::Equivalent if second == EVERY_OTHER => format!("{first} among the best"),
        Finding::Equivalent => "equivalent".to_owned(),
        Finding::Inconclusive => "inconclusive".to_owned(),
        Finding::Degenerate => "degenerate".to_owned(),
    }
}

/// The effect of a row: its comparison, or against every other method the one closest to
/// beating the first method.
fn effect(row: &RowOutcome) -> String {
    let weakest = row
        .comparisons
        .iter()
        .min_by(|a, b| a.mean_interval.low.total_cmp(&b.mean_interval.low));
    match weakest {
        None => "every level degenerate".to_owned(),
        Some(c) => {
            let prefix = if row.contrast.second == EVERY_OTHER {
                format!("closest, {}: ", c.second)
            } else {
                String::new()
            };
            format!(
                "{prefix}mean {}, median {}, n = {}",
                with_interval(c.mean, c.mean_interval.low, c.mean_interval.high),
                with_interval(c.median, c.median_interval.low, c.median_interval.high),
                c.pairing.shared
            )
        }
    }
}

fn tally_against_every_other(row: &RowOutcome) -> String {
    if row.contrast.second != EVERY_OTHER {
        return String::new();
    }
    let count = |f: fn(&Comparison) -> bool| row.comparisons.iter().filter(|c| f(c)).count();
    use trilab::experiments::comparison::Verdict as V;
    format!(
        " (of {}: better than {}, equivalent to {}, inconclusive against {}, beaten by {})",
        row.comparisons.len(),
        count(|c| c.verdict == V::FirstBetter),
        count(|c| c.verdict == V::Equivalent),
        count(|c| c.verdict == V::Inconclusive),
        count(|c| c.verdict == V::SecondBetter),
    )
}

fn seeds_cell(row: &RowOutcome, seeds: usize) -> String {
    let stability = if row.stable { "" } else { ", unstable" };
    format!("{}/{seeds}{stability}", row.agreeing)
}

fn claim_verdict(claim: &ClaimOutcome) -> String {
    if claim.claim.expected.is_empty() {
        return "(a question, not a claim)".to_owned();
    }
    let t = claim.tally();
    let rows = claim.rows.len();
    let label = if t.agree == rows {
        "agrees"
    } else if t.agree == 0 && t.contradict > 0 {
        "disagrees"
    } else if t.agree == 0 {
        "not confirmed"
    } else {
        "partly agrees"
    };
    format!(
        "**{label}**: of {rows} rows, {} stably as the paper says, {} stably the opposite, {} \
         stably neither, {} unstable",
        t.agree, t.contradict, t.neither, t.unstable
    )
}

fn effect_range(claim: &ClaimOutcome) -> String {
    let means: Vec<f64> = claim
        .rows
        .iter()
        .filter(|r| r.contrast.second != EVERY_OTHER)
        .flat_map(|r| r.comparisons.iter().map(|c| c.mean))
        .collect();
    if means.is_empty() {
        return "see the rows".to_owned();
    }
    let (low, high) = means
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), m| {
            (l.min(*m), h.max(*m))
        });
    format!(
        "mean relative difference {} to {}",
        percent(low),
        percent(high)
    )
}

/// The whole report.
pub fn reproduction_md(
    presets: &[Preset],
    results: &Results,
    reproduction: &Reproduction,
) -> String {
    let seeds = reproduction.seeds.len();
    let first_seed = reproduction.seeds[0];
    let contrasts: usize = reproduction
        .claims
        .iter()
        .flat_map(|c| &c.rows)
        .map(|r| r.comparisons.len())
        .sum();
    let mut out = String::new();
    let _ = write!(
        out,
        "# Reproduction report: \"Optimal Triangulation Method is Not Really Optimal\"\n\n\
         Generated by `cargo run --release -- report` (do not edit): every number below comes \
         from that run. It runs each preset (`trilab presets`) with the seeds {seed_list}, \
         measures the paper's claims on the runs, and writes this page, the figures of seed \
         {first_seed} (`docs/reproduction/<preset>.svg`), the tables of \
         [`results.md`](reproduction/results.md) and the measured claims as JSON \
         ([`claims.json`](reproduction/claims.json)). `tests/reproduction_report.rs` fails when \
         a committed file differs from what the command produces; `tests/replay_figures.rs` \
         replays the paper's figures through the HTTP API and checks that the claims measured \
         on what the API returns are the ones recorded here.\n\n",
        seed_list = reproduction
            .seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", "),
    );
    let _ = write!(
        out,
        "## How a claim is judged\n\n\
         - **Paired trials.** Trial `t` of every method sees the same scene and noise, so a \
           contrast of method A with method B uses the relative difference \
           `r_t = (e_B - e_A) / ((e_A + e_B) / 2)` (positive: A has the lower error; between -2 \
           and +2, free of units), pooled over a panel's noise levels so that the high levels do \
           not dominate.\n\
         - **Failures.** A trial whose estimate is missing or not finite, or whose alignment \
           failed, is a failure of that method. A contrast pairs only the trials where both \
           methods succeeded (n below); the failure counts are in results.md, and the verdicts \
           that change when a one-sided failure counts as a loss (`r_t = +-2`) are listed \
           below.\n\
         - **Statistics.** The mean and the median of `r_t` with 95 % paired bootstrap \
           percentile intervals ({BOOTSTRAP_RESAMPLES} resamples, seeded), and the two-sided \
           Wilcoxon signed-rank p-value, Holm-corrected over the family of the {contrasts} \
           contrasts of each seed.\n\
         - **Verdict.** *A better*: both intervals above 0 and the corrected p below \
           {SIGNIFICANCE}; *equivalent*: both intervals inside +-{margin:.0} %; otherwise \
           *inconclusive*. Against every other method (`*`): *best* when better than each, \
           *among the best* when better than or equivalent to each, *beaten* when one is \
           better.\n\
         - **Seeds.** Each contrast is measured with each of the {seeds} seeds; its finding is \
           the majority's and it is *stable* when at least {STABLE_SEEDS} seeds agree. The \
           effects shown are seed {first_seed}'s.\n\
         - **Degenerate levels.** A level where both methods' median error exceeds what a \
           guess achieves (the radius of the region the points are drawn in, or \
           {CHANCE_ANGLE_ERROR_DEG:.1} degrees for the angle error, the median error of a \
           uniformly random angle) compares failed estimates and is left out; a panel with \
           every level degenerate gets no verdict.\n\n\
         Parameters the paper leaves open, and deviations from it, as the presets fix them: \
         intrinsics `f = 300 px` (640 x 480) for every synthetic experiment; SIFT instead of \
         SURF (patented, in none of the libraries trilab builds on); 100 trials per level. \
         trilab compares 11 methods where the paper compares 6.\n\n",
        margin = 100.0 * EQUIVALENCE_MARGIN,
    );

    out.push_str(
        "## The claims\n\n| claim | the paper says | trilab's effect (seed 1) | rows stable | verdict |\n|---|---|---|---|---|\n",
    );
    for claim in &reproduction.claims {
        let stable = claim.rows.iter().filter(|r| r.stable).count();
        let _ = writeln!(
            out,
            "| [`{}`](#{}) | {} | {} | {stable}/{} | {} |",
            claim.claim.id,
            claim.claim.id,
            claim.claim.statement,
            effect_range(claim),
            claim.rows.len(),
            claim_verdict(claim)
        );
    }
    for claim in &reproduction.claims {
        let _ = write!(
            out,
            "\n### {}\n\n{}\n\n{}.\n\n| preset | configuration | A vs B | trilab's effect (seed {first_seed}) | seeds agreeing | finding |\n|---|---|---|---|---|---|\n",
            claim.claim.id,
            claim.claim.statement,
            claim_verdict(claim)
        );
        for row in &claim.rows {
            let c = &row.contrast;
            let configuration = match c.pose_tertile {
                None => c.configuration.clone(),
                Some(t) => format!(
                    "{} {}",
                    c.configuration,
                    tertile_label(results, c, first_seed, t.by, t.index)
                ),
            };
            let _ = writeln!(
                out,
                "| {} | {configuration} | {} vs {} | {}{} | {} | {} |",
                c.preset,
                c.first,
                c.second,
                effect(row),
                tally_against_every_other(row),
                seeds_cell(row, seeds),
                finding_label(row.finding, &c.first, &c.second)
            );
        }
    }

    out.push_str("\n## What failures and degenerate levels change\n\n");
    let flipped: Vec<String> = reproduction
        .claims
        .iter()
        .flat_map(|c| &c.rows)
        .filter(|r| r.finding_failures_as_losses != r.findings[0])
        .map(|r| {
            format!(
                "- {} {} {} vs {}: {} on the shared trials, {} when a failure is a loss",
                r.contrast.preset,
                r.contrast.configuration,
                r.contrast.first,
                r.contrast.second,
                finding_label(r.findings[0], &r.contrast.first, &r.contrast.second),
                finding_label(
                    r.finding_failures_as_losses,
                    &r.contrast.first,
                    &r.contrast.second
                )
            )
        })
        .collect();
    if flipped.is_empty() {
        let _ = writeln!(
            out,
            "Counting a one-sided failure as a loss changes no finding of seed {first_seed}."
        );
    } else {
        let _ = writeln!(
            out,
            "Findings of seed {first_seed} that change when a one-sided failure counts as a loss:\n\n{}",
            flipped.join("\n")
        );
    }
    let degenerate: std::collections::BTreeSet<String> = reproduction
        .claims
        .iter()
        .flat_map(|c| &c.rows)
        .filter(|r| !r.degenerate_levels.is_empty() && r.contrast.second != EVERY_OTHER)
        .map(|r| {
            format!(
                "- {} {} {} vs {}: levels {}",
                r.contrast.preset,
                r.contrast.configuration,
                r.contrast.first,
                r.contrast.second,
                r.degenerate_levels
                    .iter()
                    .map(|l| format!("{l}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect();
    let degenerate: Vec<String> = degenerate.into_iter().collect();
    if degenerate.is_empty() {
        out.push_str("\nNo level was degenerate.\n");
    } else {
        let _ = writeln!(
            out,
            "\nLevels left out as degenerate (seed {first_seed}):\n\n{}",
            degenerate.join("\n")
        );
    }

    out.push_str(READING);
    out.push_str(&pose_answer(reproduction));
    out.push_str(&l2_optimality(reproduction));
    out.push_str(&certified_l2(results, reproduction));
    out.push_str(&figures(presets));
    out
}

/// Why the methods differ where they do: the argument behind the `noise-source` rows.
const READING: &str = "\n## Reading the findings\n\n\
Mid-point minimises the squared 3D distances to the rays: every ray counts the same, whatever \
its depth. L2 reprojection and the angular methods weight ray `i` by about `1 / d_i^2` (a \
pixel or an angle is a 3D distance divided by the depth). Under camera-centre noise the 3D \
offset of a ray does not grow with depth, so equal weights are the maximum-likelihood choice \
and mid-point should win; under rotation or pixel noise the offset grows with depth and \
`1 / d^2` is right, so L2 should win. The rows of [`noise-source`](#noise-source) test this \
split on fig 3's configurations, and the `uncertainty` method (docs/uncertainty.md) makes the \
weighting explicit. In full reconstructions the pose noise comes from the pipeline: heavy-\
tailed (a few runs with badly estimated poses dominate the means) and correlated with the \
pixels the points are triangulated from, which is why the report compares medians as well as \
means and bins the runs by their pose error.\n";

/// The range of pose errors of one tertile, in degrees: `translation 0.1-0.8 deg`.
fn tertile_label(
    results: &Results,
    contrast: &trilab::experiments::claims::Contrast,
    seed: u64,
    by: PoseMeasure,
    index: usize,
) -> String {
    let Some(result) = results.get(&(contrast.preset.clone(), seed)) else {
        return String::new();
    };
    let name = match by {
        PoseMeasure::Rotation => "rotation",
        PoseMeasure::TranslationDirection => "translation",
    };
    match tertile_range(result, &contrast.configuration, PoseTertile { by, index }) {
        Some((low, high)) => format!("{name} {low:.2}-{high:.2} deg"),
        None => format!("{name} tertile {} (empty)", index + 1),
    }
}

/// The answer to "does mid-point's advantage exist only where the pose failed?".
fn pose_answer(reproduction: &Reproduction) -> String {
    let Some(bins) = reproduction
        .claims
        .iter()
        .find(|c| c.claim.id == "pose-quality-bins")
    else {
        return String::new();
    };
    let mut out = String::from(
        "\n## Pose quality: where does mid-point's advantage come from?\n\n\
         The rows of [`pose-quality-bins`](#pose-quality-bins) split each reconstruction's \
         runs into tertiles of the estimated poses' largest translation-direction (and \
         rotation) error. Per preset, the tertiles (1: the best poses) where mid-point beats L2 \
         and where L2 beats mid-point, by the majority of seeds (tertile: finding):\n\n",
    );
    let mut presets: Vec<&str> = bins
        .rows
        .iter()
        .map(|r| r.contrast.preset.as_str())
        .collect();
    presets.dedup();
    let (mut only_worst, mut better_poses, mut nowhere) = (0, 0, 0);
    for preset in &presets {
        let leads: Vec<usize> = bins
            .rows
            .iter()
            .filter(|r| r.contrast.preset == *preset && r.stable)
            .filter(|r| r.finding == Finding::FirstBetter)
            .filter_map(|r| r.contrast.pose_tertile.map(|t| t.index))
            .collect();
        if leads.is_empty() {
            nowhere += 1;
        } else if leads.iter().all(|&t| t == 2) {
            only_worst += 1;
        } else {
            better_poses += 1;
        }
    }
    let _ = write!(
        out,
        "**The answer, over {} reconstructions:** mid-point's stable lead over L2 is confined to \
         the worst third of the poses in {only_worst}, reaches the better two thirds in \
         {better_poses}, and appears in no tertile in {nowhere}.\n\n",
        presets.len()
    );
    for preset in presets {
        for (by, name) in [
            (PoseMeasure::TranslationDirection, "translation direction"),
            (PoseMeasure::Rotation, "rotation"),
        ] {
            let rows: Vec<&RowOutcome> = bins
                .rows
                .iter()
                .filter(|r| {
                    r.contrast.preset == preset
                        && r.contrast.pose_tertile.is_some_and(|t| t.by == by)
                })
                .collect();
            let findings: Vec<String> = rows
                .iter()
                .filter_map(|r| {
                    let t = r.contrast.pose_tertile?;
                    let unstable = if r.stable { "" } else { " (unstable)" };
                    Some(format!(
                        "{}: {}{unstable}",
                        t.index + 1,
                        finding_label(r.finding, &r.contrast.first, &r.contrast.second)
                    ))
                })
                .collect();
            let same = rows.windows(2).all(|w| w[0].finding == w[1].finding);
            let _ = writeln!(
                out,
                "- `{preset}`, by {name}: {}; {}",
                findings.join(", "),
                if same {
                    "the same in every tertile"
                } else {
                    "the findings differ between tertiles"
                }
            );
        }
    }
    out
}

fn l2_optimality(reproduction: &Reproduction) -> String {
    let mut out = format!(
        "\n## Three views: is L2's local minimum the least-cost one?\n\n\
         For more than two views trilab's `l2` starts with Levenberg-Marquardt from the best \
         linear start, a local minimum (the paper: L2 is \"hard to be used for more than two \
         camera images\"; mid-point has a closed form for any number); this section measures \
         that first search (`l2` itself then tests it for global optimality and, where the \
         test fails, runs the extra starts below, docs/triangulation.md). Every point of every run is \
         triangulated again from each view pair's exact two-view optimum, refined on all \
         views; a point is *beaten* when one of these costs less by more than \
         {BEATEN_RELATIVE_DECREASE:e} of its cost.\n\n\
         A beaten point whose local minimum lies over {FAR_FACTOR:.0} times farther from \
         camera 0 than the multi-start one ran off towards infinity.\n\n\
         | preset | seed | runs | points | beaten | of which ran off | largest cost decrease |\n|---|---|---|---|---|---|---|\n"
    );
    for row in &reproduction.l2_optimality {
        let total_points: usize = row.seeds.iter().map(|s| s.points).sum();
        let total_beaten: usize = row.seeds.iter().map(|s| s.beaten).sum();
        let total_far: usize = row.seeds.iter().map(|s| s.ran_off).sum();
        for s in &row.seeds {
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} | {:.2e} |",
                row.preset,
                s.seed,
                s.runs,
                s.points,
                s.beaten,
                s.ran_off,
                s.largest_relative_decrease
            );
        }
        let _ = writeln!(
            out,
            "| {} | all | | {total_points} | {total_beaten} ({:.3} %) | {total_far} | |",
            row.preset,
            100.0 * total_beaten as f64 / total_points.max(1) as f64
        );
    }
    out
}

/// The `l2` series of one configuration of a reconstruction (every subset's, in order, for
/// [`ALL_SUBSETS`]: its own series carries no runs).
fn l2_series<'a>(
    result: &'a trilab::experiments::ExperimentResult,
    configuration: &str,
) -> Vec<&'a trilab::experiments::Series> {
    result
        .series
        .iter()
        .filter(|s| s.method == Method::L2.id())
        .filter(|s| {
            if configuration == ALL_SUBSETS {
                s.configuration != ALL_SUBSETS
            } else {
                s.configuration == configuration
            }
        })
        .collect()
}

/// Over every seed of a three-view preset's configuration: the `l2` points certified, and
/// the runs whose every `l2` point is (of the runs with `l2` points).
fn certified_counts(
    results: &Results,
    reproduction: &Reproduction,
    preset: &str,
    configuration: &str,
) -> (Certified, usize, usize) {
    let mut per_run: Vec<Certified> = Vec::new();
    for &seed in &reproduction.seeds {
        if let Some(result) = results.get(&(preset.to_owned(), seed)) {
            for series in l2_series(result, configuration) {
                per_run.extend(series.runs.iter().filter_map(|r| r.certified));
            }
        }
    }
    let with_points = per_run.iter().filter(|c| c.points > 0).count();
    let whole = per_run
        .iter()
        .filter(|c| c.points > 0 && c.certified == c.points)
        .count();
    (Certified::sum(&per_run), whole, with_points)
}

/// Does "L2 loses with three views" survive when L2 is the certified optimum?
fn certified_l2(results: &Results, reproduction: &Reproduction) -> String {
    let Some(certified) = reproduction.certified_l2.first() else {
        return String::new();
    };
    let seeds = reproduction.seeds.len();
    let first_seed = reproduction.seeds[0];
    let mut out = String::from(
        "\n## Three views: does \"L2 loses\" survive when L2 is the certified optimum?\n\n\
         With three or more views every `l2` point is a Levenberg-Marquardt local minimum \
         tested for global optimality (the IJCV 2013 convexity test, docs/triangulation.md): \
         *certified* when the test proves it the global L2 minimum over the points in front of \
         the cameras; an uncertified point is the best of the extra starts from every view \
         pair's optimum, which the test cannot prove. Below, per three-view reconstruction and \
         over every seed: the `l2` points certified, the runs whose every `l2` point is \
         certified, mid-point against L2 on every run (the row of the claims above) and on the \
         certified runs only (a family of its own for the Holm correction; effect of seed ",
    );
    let _ = write!(
        out,
        "{first_seed}). The certified runs are not a random sample: the test passes more often \
         where the residuals are small, that is where the estimated poses are good, so read \
         the last column with the pose-quality tertiles above.\n\n\
         | preset | l2 points certified | runs all certified | midpoint vs l2, every run | \
         midpoint vs l2, certified runs (seed {first_seed}) | finding, certified runs |\n\
         |---|---|---|---|---|---|\n"
    );
    let every_run = |preset: &str| {
        reproduction.claims.iter().flat_map(|c| &c.rows).find(|r| {
            r.contrast.preset == preset
                && r.contrast.first == "midpoint"
                && r.contrast.second == "l2"
                && r.contrast.pose_tertile.is_none()
                && !r.contrast.certified_l2_runs
        })
    };
    let finding_cell = |row: &RowOutcome| {
        format!(
            "{} ({})",
            finding_label(row.finding, &row.contrast.first, &row.contrast.second),
            seeds_cell(row, seeds)
        )
    };
    let (mut survives, mut lost, mut reversed) = (Vec::new(), Vec::new(), Vec::new());
    for row in &certified.rows {
        let preset = &row.contrast.preset;
        let (points, whole, runs) =
            certified_counts(results, reproduction, preset, &row.contrast.configuration);
        let all = every_run(preset);
        let all_cell = all.map_or("-".to_owned(), &finding_cell);
        let loses = all.is_some_and(|r| r.stable && r.finding == Finding::FirstBetter);
        if loses {
            let name = format!("`{preset}`");
            if row.stable && row.finding == Finding::FirstBetter {
                survives.push(name);
            } else if row.stable && row.finding == Finding::SecondBetter {
                reversed.push(name);
            } else {
                lost.push(name);
            }
        }
        let _ = writeln!(
            out,
            "| {preset} | {} / {} ({:.1} %) | {whole} / {runs} | {all_cell} | {} | {} |",
            points.certified,
            points.points,
            100.0 * points.fraction.unwrap_or(0.0),
            effect(row),
            finding_cell(row)
        );
    }
    let list = |names: &[String]| {
        if names.is_empty() {
            "none".to_owned()
        } else {
            names.join(", ")
        }
    };
    let _ = write!(
        out,
        "\n**The answer, over {} three-view reconstructions:** mid-point is stably better than \
         L2 over every run in {} ({}). On the runs where every L2 point is certified the global \
         optimum, mid-point stays stably better in {} ({}), loses its stable lead (equivalent, \
         inconclusive or unstable) in {} ({}), and L2 becomes stably better in {} ({}).\n",
        certified.rows.len(),
        survives.len() + lost.len() + reversed.len(),
        list(&[survives.clone(), lost.clone(), reversed.clone()].concat()),
        survives.len(),
        list(&survives),
        lost.len(),
        list(&lost),
        reversed.len(),
        list(&reversed),
    );
    out
}

fn figures(presets: &[Preset]) -> String {
    let mut out = String::from("\n## Figures (seed 1)\n\n");
    for preset in presets {
        let _ = writeln!(
            out,
            "- [`{}`](reproduction/{}.svg) (fig. {}{}): {}",
            preset.id,
            preset.id,
            preset.figure,
            if preset.paper { "" } else { ", extra" },
            preset.caption
        );
    }
    for id in [
        "fig3-position",
        "fig8-two-camera-summary",
        "fig11-three-camera-summary",
        "fig13-fountain-two-view-summary",
    ] {
        if presets.iter().any(|p| p.id == id) {
            let _ = write!(out, "\n![{id}](reproduction/{id}.svg)\n");
        }
    }
    out
}
