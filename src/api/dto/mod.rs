//! Request and response bodies of the API and their conversion to library types.

pub mod adjustment_result;
pub mod arrow_request;
pub mod arrow_response;
pub mod bundle_adjustment;
pub mod camera;
pub mod dataset;
pub mod export;
pub mod fields;
pub mod import;
pub mod info;
pub mod job;
pub mod job_meta;
pub mod job_result;
pub mod method;
pub mod point;
pub mod point_results;
pub mod reconstruction;
pub mod reconstruction_evaluation;
pub mod reconstruction_result;
pub mod triangulate;
pub mod triangulate_columns;
pub mod triangulate_json;
pub mod uncertainty;
