//! Completion notifications (webhooks): where a job may announce its end, how the body is
//! signed, and the deliverer that posts it with retries.

mod allow;
mod deliverer;
mod signature;

pub use allow::{AllowEntry, WebhookAllow};
pub use deliverer::{Deliverer, RenderJob, WebhookOptions, backoff};
pub use signature::{SIGNATURE_HEADER, sign};
