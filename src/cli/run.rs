use std::path::{Path, PathBuf};
use std::time::Instant;

use trilab::experiments::figures::figure_png;
use trilab::experiments::{self, ExperimentSpec, SpecOverrides, figures, preset};

use crate::cli::output::CliError;
use crate::cli::progress::Bar;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// A preset id (see `trilab presets`) or the path of a spec JSON file.
    experiment: String,
    /// Where to write the result JSON.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Where to write the experiment's main figure: PNG when the path ends in `.png`,
    /// SVG otherwise.
    #[arg(long)]
    figure: Option<PathBuf>,
    /// A directory to write every figure of the result into, as NAME.svg (and NAME.png
    /// with `--png`).
    #[arg(long)]
    figures_dir: Option<PathBuf>,
    /// With `--figures-dir`: write a PNG of every figure beside its SVG.
    #[arg(long, requires = "figures_dir")]
    png: bool,
    /// Replace the number of trials (or runs).
    #[arg(long)]
    trials: Option<usize>,
    /// Replace the seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

pub fn run(args: Args) -> Result<(), CliError> {
    let (spec, figure_name) = load(&args.experiment)?;
    let spec = spec.with_overrides(&SpecOverrides {
        trials: args.trials,
        seed: args.seed,
        ..SpecOverrides::default()
    })?;
    let progress = Bar::new(args.quiet);
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(threads) = args.threads {
        pool = pool.num_threads(threads);
    }
    let started = Instant::now();
    let result = pool
        .build()?
        .install(|| experiments::run(&spec, &progress))?;
    let elapsed = started.elapsed();
    progress.finish();
    let drawn = figures(&result);
    if let Some(path) = &args.out {
        std::fs::write(path, serde_json::to_string_pretty(&result)? + "\n")?;
    }
    if let Some(path) = &args.figure {
        let figure = figure_name
            .and_then(|name| drawn.iter().find(|f| f.name == name))
            .or(drawn.first())
            .ok_or("this experiment draws no figure")?;
        write_figure(path, &figure.svg)?;
    }
    if let Some(dir) = &args.figures_dir {
        std::fs::create_dir_all(dir)?;
        for figure in &drawn {
            std::fs::write(dir.join(format!("{}.svg", figure.name)), &figure.svg)?;
            if args.png {
                write_figure(&dir.join(format!("{}.png", figure.name)), &figure.svg)?;
            }
        }
    }
    if !args.quiet {
        eprintln!(
            "{}: {} series in {:.3} s",
            args.experiment,
            result.series.len(),
            elapsed.as_secs_f64()
        );
    }
    if args.out.is_none() && args.figure.is_none() && args.figures_dir.is_none() {
        super::output::print_stdout(&(serde_json::to_string_pretty(&result)? + "\n"))?;
    }
    Ok(())
}

/// Writes a figure to `path`: rasterised when the extension is `png`, the SVG otherwise.
fn write_figure(path: &Path, svg: &str) -> Result<(), CliError> {
    let is_png = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if is_png {
        let png = figure_png(svg).map_err(|e| format!("{}: {e}", path.display()))?;
        std::fs::write(path, png)?;
    } else {
        std::fs::write(path, svg)?;
    }
    Ok(())
}

/// A preset by id, or a spec file; with the preset's main figure name.
fn load(experiment: &str) -> Result<(ExperimentSpec, Option<String>), CliError> {
    if let Some(preset) = preset(experiment) {
        return Ok((preset.spec, Some(preset.figure_name)));
    }
    let path = Path::new(experiment);
    if !path.exists() {
        return Err(format!(
            "'{experiment}' is neither a preset id (see `trilab presets`) nor a spec file"
        )
        .into());
    }
    let text = std::fs::read_to_string(path)?;
    let spec: ExperimentSpec =
        serde_json::from_str(&text).map_err(|e| format!("{experiment}: {e}"))?;
    Ok((spec, None))
}
