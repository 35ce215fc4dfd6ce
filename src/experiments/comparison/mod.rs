//! Paired comparison of two methods over the same trials: relative differences, their
//! bootstrap intervals, the Wilcoxon signed-rank test, Holm's correction over a family of
//! comparisons, and a verdict.
//!
//! [`compare`] pairs trial `t` of method A with trial `t` of method B (same scene, same
//! noise), pools the relative differences of every level and returns a [`Comparison`];
//! [`holm_adjust`] corrects the p-values of a family of comparisons and recomputes their
//! verdicts. [`wilcoxon_signed_rank`], [`bootstrap_interval`] and [`holm`] are the pieces,
//! each checked against scipy 1.17 (`tests/comparison_scipy.rs`).

mod bootstrap;
mod holm;
mod paired;
mod wilcoxon;

pub use bootstrap::{BOOTSTRAP_RESAMPLES, Interval, Statistic, bootstrap_interval};
pub use holm::holm;
pub use paired::{
    Comparison, EQUIVALENCE_MARGIN, Evidence, Level, Pairing, SIGNIFICANCE, Verdict, compare,
    holm_adjust, relative_difference,
};
pub use wilcoxon::wilcoxon_signed_rank;
