//! The `trilab` command line: serve the API, run experiments locally, print the OpenAPI spec.
//!
//! Each subcommand lives in its own file under `src/cli/`.

mod cli;

use clap::Parser;

/// mimalloc as the global allocator: it keeps and reuses freed memory instead of returning
/// large blocks to the system, so batch and request buffers do not page-fault afresh on
/// every call (glibc's malloc maps and unmaps every block above its 32 MB threshold).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
