use trilab::triangulation::Method;

use super::CliError;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<(), CliError> {
    let infos: Vec<_> = Method::ALL.iter().map(|m| m.info()).collect();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&infos)?);
        return Ok(());
    }
    for info in infos {
        println!(
            "{:<14} {:<22} {}: {}",
            info.id, info.views, info.name, info.cost
        );
    }
    Ok(())
}
