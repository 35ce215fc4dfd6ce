//! `trilab reconstruct`: a `POST /v1/reconstructions` body run in-process as the
//! `reconstruction` job runs it, with the server's default limits: the job's result
//! document on standard output or in a file, its figures in a directory.

use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressStyle};
use trilab::api::config::Limits;
use trilab::api::dto::reconstruction::ReconstructionRequest;
use trilab::api::kinds::reconstruction::ReconstructionJob;
use trilab::jobs::{Document, JobFailure, JobKind, JobProgress};

use crate::cli::output::{CliError, parse_json, read_input, write_stdout};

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

/// An indicatif progress bar as the job's progress: the pipeline's steps and its stage.
struct Bar(ProgressBar);

impl JobProgress for Bar {
    fn set_total(&self, total: u64) {
        self.0.set_length(total);
    }
    fn advance(&self, units: u64) {
        self.0.inc(units);
    }
    fn set_stage(&self, stage: &'static str) {
        self.0.set_message(stage);
    }
    fn is_cancelled(&self) -> bool {
        false
    }
}

pub fn run(args: Args) -> Result<(), CliError> {
    let name = if args.request == "-" {
        "<stdin>"
    } else {
        &args.request
    };
    let request: ReconstructionRequest = parse_json(read_input(&args.request, name)?, name)?;
    let job = ReconstructionJob {
        limits: Limits::default(),
    };
    // The checks of a submission, with the same messages and pointers as its 422.
    job.validate(&request).map_err(|e| format!("{name}: {e}"))?;
    let input = Document::from_json(&serde_json::to_value(&request)?);
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(0)
    };
    bar.set_style(ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} {msg}",
    )?);
    let progress = Bar(bar);
    let output = job.run(&input, &progress).map_err(|e| match e {
        JobFailure::Failed(reason) => format!("{name}: {reason}"),
        JobFailure::Cancelled => format!("{name}: stopped"),
    })?;
    progress.0.finish_and_clear();
    if let Some(dir) = &args.figures_dir {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        for figure in &output.figures {
            let path = dir.join(format!("{}.svg", figure.name));
            std::fs::write(&path, &figure.svg).map_err(|e| format!("{}: {e}", path.display()))?;
        }
    }
    let mut bytes = output.result.bytes;
    bytes.push(b'\n');
    match &args.out {
        Some(path) => {
            std::fs::write(path, bytes).map_err(|e| format!("{}: {e}", path.display()))?;
        }
        None => write_stdout(&bytes)?,
    }
    Ok(())
}
