//! `trilab import`: models of other tools as `POST /v1/triangulate` bodies.

use std::path::PathBuf;

use trilab::api::usecase::import::colmap_request;
use trilab::io::colmap::{ColmapError, read_model_dir};

use crate::cli::output::CliError;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, clap::Subcommand)]
enum Command {
    /// Print the triangulation request of a COLMAP sparse model folder (cameras, images and
    /// points3D, each .bin or .txt): one camera per image, one point per 3D point.
    Colmap(ColmapArgs),
}

#[derive(Debug, clap::Args)]
struct ColmapArgs {
    /// The model folder (e.g. `sparse/0`).
    dir: PathBuf,
    /// Write the JSON to this file instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<(), CliError> {
    match args.command {
        Command::Colmap(colmap) => run_colmap(colmap),
    }
}

fn run_colmap(args: ColmapArgs) -> Result<(), CliError> {
    let dir = &args.dir;
    // Errors about a file name it alone (`images.bin: truncated at byte ...`): say where.
    let located = |e: ColmapError| match e {
        ColmapError::MissingFile { .. } | ColmapError::Io { .. } => e.to_string(),
        other => format!("{}: {other}", dir.display()),
    };
    let model = read_model_dir(dir).map_err(located)?;
    let file = |stem: &str| {
        let bin = format!("{stem}.bin");
        if dir.join(&bin).is_file() {
            bin
        } else {
            format!("{stem}.txt")
        }
    };
    let request = colmap_request(&model, &file("images"), &file("points3D")).map_err(located)?;
    let json = serde_json::to_string(&request)? + "\n";
    match &args.out {
        Some(path) => std::fs::write(path, json)
            .map_err(|e| format!("{}: cannot write: {e}", path.display()))?,
        None => super::output::print_stdout(&json)?,
    }
    Ok(())
}
