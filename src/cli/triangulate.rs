//! `trilab triangulate`: a `POST /v1/triangulate` body (JSON, or an Arrow IPC stream)
//! triangulated in-process, with the server's default limits, written in any of the API's
//! output formats.

use std::io::IsTerminal;
use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressStyle};
use trilab::api::config::Limits;
use trilab::api::dto::arrow_request::request_from_arrow;
use trilab::api::dto::export::Format;
use trilab::api::dto::fields::{FieldName, Fields};
use trilab::api::dto::method::MethodId;
use trilab::api::dto::triangulate::{MethodResultDto, TriangulateRequest, TriangulateResponse};
use trilab::api::kinds::triangulation::CHUNK;
use trilab::api::usecase::export::export;
use trilab::api::usecase::triangulate::prepare;

use crate::cli::output::{CliError, input_name, parse_json, read_input, write_output};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The request (the body of POST /v1/triangulate: JSON, or an Arrow IPC stream), or `-`
    /// for standard input.
    request: String,
    /// Methods to run instead of the request's, comma separated (`l2,midpoint`).
    #[arg(long, value_delimiter = ',')]
    methods: Option<Vec<String>>,
    /// json, csv, ply, ply-ascii, colmap (a zip of the COLMAP text model) or arrow (an Arrow
    /// IPC stream of every method).
    #[arg(long, default_value = "json")]
    format: String,
    /// The per-point fields of a json or arrow result, comma separated (`position,status`),
    /// instead of the request's `options.fields`.
    #[arg(long, value_delimiter = ',')]
    fields: Option<Vec<String>>,
    /// The method whose points a format other than json holds, when there are several.
    #[arg(long)]
    method: Option<String>,
    /// Write here instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<(), CliError> {
    let format = Format::parse(&args.format).map_err(|e| format!("--format: {e}"))?;
    if format.is_binary() && args.out.is_none() && std::io::stdout().is_terminal() {
        return Err(format!(
            "{} is binary: give --out PATH or redirect standard output",
            format.id()
        )
        .into());
    }
    let name = input_name(&args.request);
    let limits = Limits::default();
    let mut request = read_request(&args.request, name, &limits)?;
    if let Some(fields) = args.fields {
        let fields = fields
            .iter()
            .map(|f| FieldName::parse(f.trim()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| format!("--fields: {e}"))?;
        request.options.fields = Some(Fields::of(fields));
    }
    if let Some(methods) = args.methods {
        request.methods = methods
            .into_iter()
            .map(|m| MethodId::try_from(m.trim().to_owned()))
            .collect::<Result<_, _>>()
            .map_err(|e| format!("--methods: {e}"))?;
    }
    let response = triangulate(&request, &limits).map_err(|e| format!("{name}: {e}"))?;
    let method = args.method.as_deref();
    let mut bytes = export(
        &request,
        &response,
        format,
        method,
        &limits,
        "triangulation",
    )
    .map_err(|e| match format {
        Format::Json => format!("{name}: {e}"),
        _ => format!("{name}: {e}").replace("method=ID", "--method ID"),
    })?
    .bytes;
    if format == Format::Json {
        bytes.push(b'\n');
    }
    write_output(args.out.as_deref(), &bytes)
}

/// The request of the file `path` (`-`: standard input), JSON or an Arrow IPC stream (by
/// its first bytes); errors name `name` and the position, and the field of a data error.
fn read_request(path: &str, name: &str, limits: &Limits) -> Result<TriangulateRequest, CliError> {
    let bytes = read_input(path, name)?;
    if trilab::io::arrow::looks_like_stream(&bytes) {
        return request_from_arrow(&bytes, limits).map_err(|e| format!("{name}: {e}").into());
    }
    parse_json(bytes, name)
}

/// The use case run in chunks, with a progress bar on a terminal for large requests.
fn triangulate(
    request: &TriangulateRequest,
    limits: &Limits,
) -> Result<TriangulateResponse, trilab::api::error::ApiError> {
    let prepared = prepare(request, limits)?;
    let count = request.points.len();
    let total = count * request.methods.len();
    let bar = if total > CHUNK && std::io::stderr().is_terminal() {
        ProgressBar::new(total as u64)
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) =
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} ({eta})")
    {
        bar.set_style(style);
    }
    let mut results = Vec::with_capacity(request.methods.len());
    for &method in &request.methods {
        let mut points = Vec::with_capacity(count);
        for first in (0..count).step_by(CHUNK) {
            let chunk = first..count.min(first + CHUNK);
            let done = chunk.len() as u64;
            points.extend(prepared.points(method, chunk)?);
            bar.inc(done);
        }
        results.push(MethodResultDto::new(method, points));
    }
    bar.finish_and_clear();
    Ok(TriangulateResponse { results })
}
