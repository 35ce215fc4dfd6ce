//! What the root finders return: the roots found (at most [`MAX_DEGREE`], without
//! allocation) or why the input was rejected.

use std::ops::Deref;

use thiserror::Error;

/// The highest degree [`super::real_roots`] accepts (the five-point solver needs 10).
pub const MAX_DEGREE: usize = 12;

/// Why [`super::real_roots`] rejected its input.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum PolynomialError {
    #[error("polynomial coefficient {index} is not a finite number")]
    NonFiniteCoefficient { index: usize },
    #[error("polynomial degree {degree} exceeds the supported maximum {MAX_DEGREE}")]
    DegreeTooHigh { degree: usize },
    #[error("root search interval [{lower}, {upper}] is empty or not a number")]
    InvalidInterval { lower: f64, upper: f64 },
}

/// The real roots found by [`super::real_roots`], sorted ascending; dereferences to `&[f64]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Roots {
    values: [f64; MAX_DEGREE],
    len: usize,
}

impl Roots {
    pub(super) const fn empty() -> Self {
        Self {
            values: [0.0; MAX_DEGREE],
            len: 0,
        }
    }

    pub(super) fn push(&mut self, x: f64) {
        // At most `degree` roots are ever pushed per level: monotone pieces hold one each.
        if self.len < MAX_DEGREE {
            self.values[self.len] = x;
            self.len += 1;
        }
    }
}

impl Deref for Roots {
    type Target = [f64];

    fn deref(&self) -> &[f64] {
        &self.values[..self.len]
    }
}
