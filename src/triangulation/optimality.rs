use serde::{Deserialize, Serialize};

/// How a method's point is known to minimise its cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Certificate {
    /// A local optimality test passed that proves the point a global minimum.
    Certified,
    /// A closed form that enumerates every stationary point (two-view L2).
    Exact,
    /// A bisection bracketed the global minimum within `gap`.
    Bisection,
    /// No proof: the point is a local minimum, or the best of several.
    NotCertified,
}

/// The optimality of one point for the methods that report it (`linf`, `angular-linf`
/// for more than two views, `l2`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Optimality {
    pub certificate: Certificate,
    /// The cost at the point, in the method's units (pixels for `linf`, degrees for
    /// `angular-linf`, squared pixels for `l2`).
    pub cost: f64,
    /// Upper bound minus lower bound of the global minimum, where a bisection ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gap: Option<f64>,
    /// Local searches run, where more than one start was tried.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub starts: Option<usize>,
    /// Whether the extra starts found a lower cost than the first search.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub moved: Option<bool>,
}

impl Optimality {
    /// A certificate and cost with no bisection and one start.
    pub fn new(certificate: Certificate, cost: f64) -> Self {
        Self {
            certificate,
            cost,
            gap: None,
            starts: None,
            moved: None,
        }
    }
}
