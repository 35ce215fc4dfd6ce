use trilab::experiments::presets;

use super::CliError;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print the presets with their full specs as JSON instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<(), CliError> {
    let all = presets();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&all)?);
        return Ok(());
    }
    for preset in all {
        let kind = preset.spec.kind();
        println!(
            "{:<32} fig {:<3} {kind:<26} {}",
            preset.id, preset.figure, preset.caption
        );
    }
    Ok(())
}
