//! How the report writes a contrast's finding, effect and seeds, and a claim's verdict.

use trilab::experiments::claims::{ClaimOutcome, EVERY_OTHER, Finding, RowOutcome};

pub(super) fn percent(value: f64) -> String {
    format!("{:+.1} %", 100.0 * value)
}

/// `+3.1 % [+1.2, +5.0]`.
pub(super) fn with_interval(value: f64, low: f64, high: f64) -> String {
    format!(
        "{} [{:+.1}, {:+.1}]",
        percent(value),
        100.0 * low,
        100.0 * high
    )
}

pub(super) fn finding_label(finding: Finding, first: &str, second: &str) -> String {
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
pub(super) fn effect(row: &RowOutcome) -> String {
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

pub(super) fn seeds_cell(row: &RowOutcome, seeds: usize) -> String {
    let stability = if row.stable { "" } else { ", unstable" };
    format!("{}/{seeds}{stability}", row.agreeing)
}

pub(super) fn claim_verdict(claim: &ClaimOutcome) -> String {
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
