//! `trilab reconstruct`: a `POST /v1/reconstructions` body run in-process as the
//! `reconstruction` job runs it, with the server's default limits: the job's result
//! document on standard output or in a file, its figures in a directory.

use std::path::PathBuf;

use trilab::api::config::Limits;
use trilab::api::dto::reconstruction::ReconstructionRequest;
use trilab::api::kinds::reconstruction::ReconstructionJob;
use trilab::jobs::{Document, JobFailure, JobKind};

use crate::cli::output::{CliError, input_name, parse_json, read_input, write_output};
use crate::cli::progress::Bar;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The request (the body of POST /v1/reconstructions), or `-` for standard input.
    request: String,
    /// Write the result JSON here instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
    /// A directory to write the result's figures into, as NAME.svg (the point errors, when
    /// the request gives ground-truth points).
    #[arg(long)]
    figures_dir: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

pub fn run(args: Args) -> Result<(), CliError> {
    let name = input_name(&args.request);
    let request: ReconstructionRequest = parse_json(read_input(&args.request, name)?, name)?;
    let job = ReconstructionJob {
        limits: Limits::default(),
    };
    // The checks of a submission, with the same messages and pointers as its 422.
    job.validate(&request).map_err(|e| format!("{name}: {e}"))?;
    let input = Document::from_json(&serde_json::to_value(&request)?);
    let progress = Bar::new(args.quiet);
    let output = job.run(&input, &progress).map_err(|e| match e {
        JobFailure::Failed(reason) => format!("{name}: {reason}"),
        JobFailure::Cancelled => format!("{name}: stopped"),
    })?;
    progress.finish();
    if let Some(dir) = &args.figures_dir {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        for figure in &output.figures {
            let path = dir.join(format!("{}.svg", figure.name));
            std::fs::write(&path, &figure.svg).map_err(|e| format!("{}: {e}", path.display()))?;
        }
    }
    let mut bytes = output.result.bytes;
    bytes.push(b'\n');
    write_output(args.out.as_deref(), &bytes)
}
