//! The report page of a job (`GET /v1/jobs/{id}/report`): its status and timings, links to
//! its documents, its figures with their captions, the tables of its result and its input.

use serde_json::Value;
use time::format_description::well_known::Rfc3339;

use crate::api::dto::reconstruction_result::ReconstructionResultDto;
use crate::api::dto::triangulate::{SummaryDto, TriangulateResponse};
use crate::api::error::{ApiError, internal};
use crate::api::usecase::triangulation_documents::read_response;
use crate::experiments::{ExperimentResult, Figure};
use crate::io::report_page::{ReportPage, Table, experiment_page, number};
use crate::jobs::{Document, JobRecord, JobStatus};

/// Arrays of the input longer than this are shown by their first elements and a count.
const SHOWN_ELEMENTS: usize = 5;

/// The page of `record`, from its stored `input` (as JSON), `result` (when it succeeded)
/// and `figures` (name, SVG).
pub fn job_page(
    record: &JobRecord,
    input: &Value,
    result: Option<&Document>,
    figures: Vec<(String, String)>,
) -> Result<ReportPage, ApiError> {
    let id = record.id;
    let stored = || -> Vec<Figure> {
        figures
            .iter()
            .map(|(name, svg)| Figure {
                name: name.clone(),
                svg: svg.clone(),
                caption: String::new(),
            })
            .collect()
    };
    let mut page = match (record.kind.as_str(), result) {
        ("experiment", Some(document)) => {
            let result: ExperimentResult = document
                .parse_json()
                .map_err(|e| internal("reading an experiment result", e))?;
            experiment_page(&result)
        }
        ("reconstruction", Some(document)) => {
            let result: ReconstructionResultDto = document
                .parse_json()
                .map_err(|e| internal("reading a reconstruction result", e))?;
            ReportPage {
                figures: stored(),
                tables: reconstruction_tables(&result),
                ..ReportPage::default()
            }
        }
        ("triangulation", Some(document)) => {
            let result: TriangulateResponse = read_response(document)
                .map_err(|e| internal("reading a triangulation result", e))?;
            let summaries = result.results.iter().map(|m| (m.method.0.id(), &m.summary));
            ReportPage {
                tables: vec![summary_table(summaries)],
                ..ReportPage::default()
            }
        }
        _ => ReportPage {
            figures: stored(),
            ..ReportPage::default()
        },
    };
    page.title = format!("trilab {} job {id}", record.kind);
    if page.subtitle.is_empty() {
        page.subtitle = match record.status {
            JobStatus::Succeeded => format!("a {} job and its result", record.kind),
            status => format!("a {} job, {status}: no result yet", record.kind),
        };
    }
    page.facts = facts(record);
    page.links = links(record, &page.figures);
    page.spec = serde_json::to_string_pretty(&abridged(input)).ok();
    Ok(page)
}

fn timestamp(at: time::OffsetDateTime) -> String {
    at.format(&Rfc3339).unwrap_or_else(|_| at.to_string())
}

fn facts(record: &JobRecord) -> Vec<(String, String)> {
    let mut facts = vec![
        ("id".to_owned(), record.id.to_string()),
        ("kind".to_owned(), record.kind.clone()),
        ("status".to_owned(), record.status.to_string()),
        (
            "progress".to_owned(),
            format!("{} of {}", record.progress.done, record.progress.total),
        ),
        ("created".to_owned(), timestamp(record.created_at)),
    ];
    if let Some(started) = record.started_at {
        facts.push(("started".to_owned(), timestamp(started)));
    }
    if let Some(finished) = record.finished_at {
        facts.push(("finished".to_owned(), timestamp(finished)));
        if let Some(started) = record.started_at {
            let seconds = (finished - started).as_seconds_f64();
            facts.push(("ran for".to_owned(), format!("{seconds:.3} s")));
        }
    }
    facts.push(("attempts".to_owned(), record.attempts.to_string()));
    if let Some(error) = &record.error {
        facts.push(("error".to_owned(), error.clone()));
    }
    facts
}

fn links(record: &JobRecord, figures: &[Figure]) -> Vec<(String, String)> {
    let id = record.id;
    let mut links = vec![("the job (JSON)".to_owned(), format!("/v1/jobs/{id}"))];
    if record.status == JobStatus::Succeeded {
        links.push((
            "the result (JSON)".to_owned(),
            format!("/v1/jobs/{id}/result"),
        ));
    }
    links.push((
        "the figures (JSON list)".to_owned(),
        format!("/v1/jobs/{id}/figures"),
    ));
    for figure in figures {
        let name = &figure.name;
        links.push((
            format!("figure {name} (SVG)"),
            format!("/v1/jobs/{id}/figures/{name}.svg"),
        ));
    }
    links
}

/// `value` with every array longer than [`SHOWN_ELEMENTS`] cut to its first elements and a
/// string counting the rest, so that a request of a million points stays a readable page.
fn abridged(value: &Value) -> Value {
    match value {
        Value::Array(items) if items.len() > SHOWN_ELEMENTS => {
            let mut kept: Vec<Value> = items[..SHOWN_ELEMENTS].iter().map(abridged).collect();
            kept.push(Value::String(format!(
                "... {} more",
                items.len() - SHOWN_ELEMENTS
            )));
            Value::Array(kept)
        }
        Value::Array(items) => Value::Array(items.iter().map(abridged).collect()),
        Value::Object(map) => Value::Object(
            map.iter()
                .map(|(key, value)| (key.clone(), abridged(value)))
                .collect(),
        ),
        other => other.clone(),
    }
}

/// The status counts and reprojection errors of each method's points.
fn summary_table<'a>(summaries: impl Iterator<Item = (&'a str, &'a SummaryDto)>) -> Table {
    let rows = summaries
        .map(|(method, s)| {
            vec![
                method.to_owned(),
                s.points.to_string(),
                s.ok.to_string(),
                s.behind_camera.to_string(),
                s.low_parallax.to_string(),
                s.degenerate.to_string(),
                s.not_converged.to_string(),
                s.undistortion_failed.to_string(),
                number(s.mean_reprojection_error_px),
                number(s.max_reprojection_error_px),
            ]
        })
        .collect();
    Table {
        caption: "Points by status and reprojection error (px) per method".to_owned(),
        header: [
            "method",
            "points",
            "ok",
            "behind camera",
            "low parallax",
            "degenerate",
            "not converged",
            "undistortion failed",
            "mean reprojection error",
            "max reprojection error",
        ]
        .map(str::to_owned)
        .to_vec(),
        rows,
    }
}

fn reconstruction_tables(result: &ReconstructionResultDto) -> Vec<Table> {
    let summaries = result.results.iter().map(|m| (m.method.0.id(), &m.summary));
    let mut tables = vec![summary_table(summaries)];
    let evaluated: Vec<Vec<String>> = result
        .results
        .iter()
        .map(|m| {
            let method = m.method.0.id().to_owned();
            match (&m.evaluation, &m.evaluation_error) {
                (Some(e), _) => vec![
                    method,
                    e.stats.count.to_string(),
                    number(Some(e.stats.mean)),
                    number(Some(e.stats.median)),
                    number(Some(e.stats.std)),
                    number(Some(e.stats.min)),
                    number(Some(e.stats.max)),
                    String::new(),
                ],
                (None, error) => {
                    let mut row = vec![method];
                    row.extend(std::iter::repeat_n("-".to_owned(), 6));
                    row.push(error.clone().unwrap_or_else(|| "not evaluated".to_owned()));
                    row
                }
            }
        })
        .collect();
    if result.results.iter().any(|m| m.evaluation.is_some()) {
        tables.push(Table {
            caption: "Point errors against the ground truth after similarity alignment".to_owned(),
            header: [
                "method", "points", "mean", "median", "std", "min", "max", "note",
            ]
            .map(str::to_owned)
            .to_vec(),
            rows: evaluated,
        });
    }
    if let Some(errors) = &result.camera_errors {
        tables.push(Table {
            caption: "Camera pose errors relative to camera 0 (degrees)".to_owned(),
            header: ["camera", "rotation", "translation direction"]
                .map(str::to_owned)
                .to_vec(),
            rows: errors
                .iter()
                .map(|e| {
                    vec![
                        e.camera.to_string(),
                        number(Some(e.rotation_error_deg)),
                        number(Some(e.translation_direction_error_deg)),
                    ]
                })
                .collect(),
        });
    }
    tables
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn long_arrays_of_the_input_are_abridged_with_a_count() {
        let input = json!({"points": (0..8).collect::<Vec<_>>(), "methods": ["l2"]});
        let shown = abridged(&input);
        assert_eq!(shown["points"], json!([0, 1, 2, 3, 4, "... 3 more"]));
        assert_eq!(shown["methods"], json!(["l2"]));
    }
}
