use trilab::experiments::presets;

use crate::cli::output::CliError;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print the presets with their full specs as JSON instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<(), CliError> {
    let all = presets();
    if args.json {
        return super::output::print_stdout(&(serde_json::to_string_pretty(&all)? + "\n"));
    }
    let table: String = all
        .iter()
        .map(|preset| {
            let kind = preset.spec.kind();
            format!(
                "{:<32} fig {:<3} {kind:<26} {}\n",
                preset.id, preset.figure, preset.caption
            )
        })
        .collect();
    super::output::print_stdout(&table)
}
