//! The contrasts a figure's caption states: every method against the reference method,
//! measured by the comparison module and worded as a verdict.

use crate::experiments::claims::paired_levels;
use crate::experiments::comparison::{Comparison, Verdict, compare, holm_adjust};
use crate::experiments::{ExperimentResult, ExperimentSpec};

/// The reference method when a spec names none.
pub const DEFAULT_REFERENCE: &str = "midpoint";

/// The method the others are compared with: the spec's `reference_method`, else
/// [`DEFAULT_REFERENCE`], else the first method, whichever the result has.
pub fn reference(result: &ExperimentResult) -> Option<&str> {
    let named = match &result.spec {
        ExperimentSpec::Sensitivity(spec) => spec.reference_method.as_deref(),
        _ => None,
    };
    let has = |id: &str| result.methods.iter().any(|m| m == id);
    named
        .filter(|id| has(id))
        .or(has(DEFAULT_REFERENCE).then_some(DEFAULT_REFERENCE))
        .or(result.methods.first().map(String::as_str))
}

/// A deterministic bootstrap seed of one figure contrast (FNV-1a of its key).
pub fn seed(key: &str) -> u64 {
    key.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Every other method against `reference` in each of `configurations`, the levels of a
/// configuration pooled (degenerate ones left out, as the claims do), Holm-corrected over
/// all of them; with the configuration of each.
pub fn contrasts(
    result: &ExperimentResult,
    configurations: &[&str],
    reference: &str,
) -> Vec<(String, Comparison)> {
    let mut measured: Vec<(String, Comparison)> = Vec::new();
    for &configuration in configurations {
        for method in result.methods.iter().filter(|m| *m != reference) {
            let Ok(paired) = paired_levels(
                result,
                &result.kind,
                configuration,
                (reference, method),
                None,
            ) else {
                continue;
            };
            if paired.levels.is_empty() {
                continue;
            }
            let key = format!(
                "figure/{configuration}/{reference}/{method}/{}",
                result.seed
            );
            let comparison = compare(reference, method, &paired.borrowed(), seed(&key));
            measured.push((configuration.to_owned(), comparison));
        }
    }
    let mut family: Vec<Comparison> = measured.iter().map(|(_, c)| c.clone()).collect();
    holm_adjust(&mut family);
    measured
        .into_iter()
        .zip(family)
        .map(|((configuration, _), c)| (configuration, c))
        .collect()
}

/// `"midpoint vs l2: midpoint better, mean r = 3.1 % [2.0, 4.2]"`.
pub fn verdict_text(c: &Comparison) -> String {
    let verdict = match c.verdict {
        Verdict::FirstBetter => format!("{} better", c.first),
        Verdict::SecondBetter => format!("{} better", c.second),
        Verdict::Equivalent => "equivalent".to_owned(),
        Verdict::Inconclusive => "inconclusive".to_owned(),
    };
    format!(
        "{} vs {}: {verdict}, mean r = {:.1} % [{:.1}, {:.1}]",
        c.first,
        c.second,
        100.0 * c.mean,
        100.0 * c.mean_interval.low,
        100.0 * c.mean_interval.high
    )
}

/// The verdicts of `contrasts` as one sentence, grouped by configuration when there are
/// several; empty without contrasts.
pub fn verdict_sentence(contrasts: &[(String, Comparison)]) -> String {
    if contrasts.is_empty() {
        return String::new();
    }
    let mut groups: Vec<(&str, Vec<String>)> = Vec::new();
    for (configuration, c) in contrasts {
        match groups.last_mut() {
            Some((last, texts)) if *last == configuration => texts.push(verdict_text(c)),
            _ => groups.push((configuration, vec![verdict_text(c)])),
        }
    }
    let body = if groups.len() == 1 {
        groups[0].1.join("; ")
    } else {
        groups
            .iter()
            .map(|(configuration, texts)| format!("{configuration}: {}", texts.join("; ")))
            .collect::<Vec<_>>()
            .join(". ")
    };
    format!(
        "Pooled paired verdicts (r = (e_B - e_A) / mean, 95 % bootstrap interval, Wilcoxon, \
         Holm over the figure's {} contrasts): {body}.",
        contrasts.len()
    )
}
