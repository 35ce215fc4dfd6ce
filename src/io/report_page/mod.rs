//! Report pages: one self-contained HTML document per result (figures inline, tables,
//! specification), served by `GET /v1/jobs/{id}/report` and written by `trilab report`.

mod experiment;
mod page;

pub use experiment::{
    experiment_page, number, quantile, reference_method, statistics_tables, verdict_table,
};
pub use page::{REPORT_CSP, ReportPage, Table, escape};
