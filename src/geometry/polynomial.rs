//! Real roots of a univariate polynomial of degree at most [`MAX_DEGREE`], without an
//! eigen-solver and without allocation.

mod arithmetic;
mod bounds;
mod critical_points;
mod descartes;
mod newton;
mod real_roots;
mod roots;
mod sturm;

pub use arithmetic::multiply;
pub use real_roots::{STURM_TRUSTED_ERROR, real_roots, real_roots_trusting};
pub use roots::{MAX_DEGREE, PolynomialError, Roots};
