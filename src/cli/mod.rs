//! Subcommands of the `trilab` binary; one file per subcommand.

mod dataset;
mod healthcheck;
mod import;
mod methods;
mod openapi;
mod output;
mod presets;
mod progress;
mod reconstruct;
mod report;
mod run;
mod serve;
mod triangulate;

use clap::{Parser, Subcommand};

use output::CliError;

/// trilab: multi-view triangulation and calibrated structure-from-motion evaluation.
#[derive(Debug, Parser)]
#[command(name = "trilab", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// List the triangulation methods with their cost, views and reference.
    Methods(methods::Args),
    /// Exit 0 when a running server answers GET /health (for container healthchecks).
    Healthcheck(healthcheck::Args),
    /// List the bundled real datasets, or build one from its images and cameras.
    Dataset(dataset::Args),
    /// List the experiment presets (one per paper figure) with their captions.
    Presets(presets::Args),
    /// Run an experiment preset or spec file locally, with a progress bar.
    Run(run::Args),
    /// Regenerate (or --check) the reproduction report's figures and tables.
    Report(report::Args),
    /// Convert a model of another tool (COLMAP) into a triangulation request.
    Import(import::Args),
    /// Serve the HTTP/JSON API.
    Serve(serve::Args),
    /// Print the OpenAPI document.
    Openapi(openapi::Args),
    /// Triangulate a request file in-process, as JSON, CSV, PLY or a COLMAP model.
    Triangulate(triangulate::Args),
    /// Reconstruct a request file in-process (poses, points, bundle adjustment, evaluation),
    /// as the reconstruction job does.
    Reconstruct(reconstruct::Args),
}

pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Methods(args) => methods::run(args),
        Command::Healthcheck(args) => healthcheck::run(args),
        Command::Dataset(args) => dataset::run(args),
        Command::Presets(args) => presets::run(args),
        Command::Run(args) => run::run(args),
        Command::Report(args) => report::run(args),
        Command::Import(args) => import::run(args),
        Command::Serve(args) => serve::run(args),
        Command::Openapi(args) => openapi::run(args),
        Command::Triangulate(args) => triangulate::run(args),
        Command::Reconstruct(args) => reconstruct::run(args),
    }
}
