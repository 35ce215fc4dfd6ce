use trilab::triangulation::Method;

use crate::cli::output::CliError;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<(), CliError> {
    let infos: Vec<_> = Method::ALL.iter().map(|m| m.info()).collect();
    if args.json {
        return super::output::print_stdout(&(serde_json::to_string_pretty(&infos)? + "\n"));
    }
    let table: String = infos
        .iter()
        .map(|info| {
            format!(
                "{:<14} {:<22} {}: {}\n{:<37} {}\n",
                info.id, info.views, info.name, info.cost, "", info.reference
            )
        })
        .collect();
    super::output::print_stdout(&table)
}
