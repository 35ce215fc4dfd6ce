//! What the service does, each use case once, for the handlers and the job kinds to share.

pub mod datasets;
pub mod export;
pub mod export_colmap;
pub mod exported;
pub mod import;
pub mod merge_patch;
pub mod queue_errors;
pub mod report;
pub mod submit;
pub mod triangulate;
pub mod triangulation_documents;
