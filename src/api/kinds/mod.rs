//! The job kinds the service runs, registered with the queue by the app.

pub mod experiment;
pub mod reconstruction;
pub mod triangulation;
