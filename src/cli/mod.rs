//! Subcommands of the `trilab` binary; one file per subcommand.

mod healthcheck;
mod methods;

use clap::{Parser, Subcommand};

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
}

/// Errors of the CLI are reported as text; library errors convert into it.
pub type CliError = Box<dyn std::error::Error + Send + Sync>;

pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Methods(args) => methods::run(args),
        Command::Healthcheck(args) => healthcheck::run(args),
    }
}
