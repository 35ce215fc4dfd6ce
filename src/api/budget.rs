//! Back-pressure on `POST /v1/triangulate`: a budget of points in flight across concurrent
//! requests (`--max-points-in-flight`).
//!
//! A request holds its points from the moment its body is parsed until its response is
//! built. One that would take the budget over the limit is not queued: it gets a 503
//! `/problems/overloaded` with `Retry-After` at once, and the rejection is counted in
//! `/metrics`. A request larger than the whole budget could never run, so it is a 422
//! `/problems/limit-exceeded` at `/points` instead (a job, `POST /v1/triangulations`, has
//! no such budget).

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use tokio::sync::{OwnedSemaphorePermit, Semaphore};

use super::error::{ApiError, InvalidKind};

/// Seconds a rejected client is told to wait (`Retry-After`): a synchronous request of the
/// default budget's size takes about that long.
pub const OVERLOADED_RETRY_AFTER_S: u64 = 1;

/// The points in flight and how many requests the budget turned away.
#[derive(Debug)]
pub struct PointBudget {
    permits: Arc<Semaphore>,
    total: usize,
    rejected: AtomicU64,
}

/// Points of the budget held by one request; they return to it on drop.
#[derive(Debug)]
pub struct HeldPoints(#[allow(dead_code)] OwnedSemaphorePermit);

impl PointBudget {
    /// A budget of `total` points (at most `u32::MAX`, what a semaphore hands out at once).
    pub fn new(total: usize) -> Self {
        let total = total.min(u32::MAX as usize).min(Semaphore::MAX_PERMITS);
        Self {
            permits: Arc::new(Semaphore::new(total)),
            total,
            rejected: AtomicU64::new(0),
        }
    }

    pub fn total(&self) -> usize {
        self.total
    }

    /// Points held by requests being computed.
    pub fn in_flight(&self) -> usize {
        self.total - self.permits.available_permits()
    }

    /// Requests rejected with 503 so far.
    pub fn rejected(&self) -> u64 {
        self.rejected.load(Ordering::Relaxed)
    }

    /// Holds `points` of the budget, without waiting: 503 when the requests in flight leave
    /// too few, 422 at `/points` when `points` exceed the whole budget.
    pub fn admit(&self, points: usize) -> Result<HeldPoints, ApiError> {
        if points > self.total {
            return Err(ApiError::invalid(
                InvalidKind::Limit,
                "/points",
                format!(
                    "{points} points exceed the budget of {} points in flight: submit them as a \
                     job (POST /v1/triangulations)",
                    self.total
                ),
            ));
        }
        let wanted = u32::try_from(points).unwrap_or(u32::MAX);
        match Arc::clone(&self.permits).try_acquire_many_owned(wanted) {
            Ok(permit) => Ok(HeldPoints(permit)),
            Err(_) => {
                self.rejected.fetch_add(1, Ordering::Relaxed);
                Err(ApiError::Overloaded {
                    points,
                    budget: self.total,
                    retry_after_s: OVERLOADED_RETRY_AFTER_S,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_return_to_the_budget_when_their_request_ends() {
        let budget = PointBudget::new(10);
        let first = budget.admit(6).unwrap();
        assert_eq!(budget.in_flight(), 6);
        assert!(matches!(
            budget.admit(5),
            Err(ApiError::Overloaded { points: 5, .. })
        ));
        let second = budget.admit(4).unwrap();
        assert_eq!(budget.in_flight(), 10);
        drop((first, second));
        assert_eq!(budget.in_flight(), 0);
        assert_eq!(budget.rejected(), 1);
        assert!(matches!(budget.admit(11), Err(ApiError::Invalid { .. })));
        assert_eq!(
            budget.rejected(),
            1,
            "a request over the whole budget is a 422"
        );
    }
}
