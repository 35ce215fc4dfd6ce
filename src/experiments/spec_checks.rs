//! The checks every kind of spec shares (a trial count, a list of method ids), with the
//! default method list and the parsing of a checked one.

use super::SpecError;
use crate::sfm::ReconstructionOptions;
use crate::sfm::bundle_adjustment::BundleAdjustmentError;
use crate::triangulation::{Method, UnknownMethod};

/// Most trials (per configuration and level, or runs) one spec may ask for.
pub const MAX_TRIALS: usize = 100_000;

/// Checks that `trials` (at `pointer`) is between 1 and [`MAX_TRIALS`].
pub(super) fn validate_trials(pointer: &str, trials: usize) -> Result<(), SpecError> {
    if trials == 0 || trials > MAX_TRIALS {
        return Err(SpecError::new(
            pointer,
            format!("must be between 1 and {MAX_TRIALS}, got {trials}"),
        ));
    }
    Ok(())
}

/// Checks each id names a method of [`Method::ALL`] taking every view count, once.
/// The bundle adjustment settings of a reconstruction spec's `options`, when given.
pub(super) fn validate_adjustment(options: &ReconstructionOptions) -> Result<(), SpecError> {
    let Some(settings) = &options.bundle_adjustment else {
        return Ok(());
    };
    match settings.options().check() {
        Ok(()) => Ok(()),
        Err(BundleAdjustmentError::InvalidOption { field, reason }) => Err(SpecError::new(
            format!("/options/bundle_adjustment/{field}"),
            reason,
        )),
        Err(other) => Err(SpecError::new(
            "/options/bundle_adjustment",
            other.to_string(),
        )),
    }
}

pub(super) fn validate_methods(methods: &[String], view_counts: &[usize]) -> Result<(), SpecError> {
    for (i, id) in methods.iter().enumerate() {
        let pointer = format!("/methods/{i}");
        let method: Method = id
            .parse()
            .map_err(|e: UnknownMethod| SpecError::new(&pointer, e.to_string()))?;
        let takes = method.info().views;
        if let Some(&views) = view_counts.iter().find(|&&n| !takes.accepts(n)) {
            return Err(SpecError::new(
                pointer,
                format!("method {method} takes {takes}, but a rig has {views} cameras"),
            ));
        }
        if methods[..i].contains(id) {
            return Err(SpecError::new(
                pointer,
                format!("method {id} is listed twice"),
            ));
        }
    }
    Ok(())
}

/// Every method of [`Method::ALL`] that takes all of the view counts, by id.
pub fn default_methods(view_counts: &[usize]) -> Vec<String> {
    Method::ALL
        .iter()
        .filter(|m| view_counts.iter().all(|&n| m.info().views.accepts(n)))
        .map(|m| m.id().to_owned())
        .collect()
}

/// Parses method ids already checked by [`validate_methods`].
pub(super) fn parse_methods(ids: &[String]) -> Vec<Method> {
    ids.iter().filter_map(|id| id.parse().ok()).collect()
}
