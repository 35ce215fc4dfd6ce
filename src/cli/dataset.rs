//! `trilab dataset`: list the bundled datasets, build one from its source images.

use std::path::PathBuf;

use trilab::datasets::strecha_folder::camera_views;
use trilab::datasets::{KNOWN_SCENE_IDS, SceneDefinition, bundled, bundled_ids, known_scene};

use crate::cli::output::CliError;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, clap::Subcommand)]
enum Command {
    /// List the bundled datasets with their views and tracks.
    List,
    /// Build a dataset's tracks and reference points from its images and cameras (needs
    /// the `features` cargo feature).
    Build(BuildArgs),
    /// Write a small downscaled test pair with its cameras (the committed test fixture;
    /// needs the `features` cargo feature).
    Fixture(FixtureArgs),
}

#[derive(Debug, clap::Args)]
struct FixtureArgs {
    /// Folder with the images.
    #[arg(long)]
    images: PathBuf,
    /// Folder with the ground-truth cameras.
    #[arg(long)]
    cameras: PathBuf,
    /// The two views.
    #[arg(long, value_delimiter = ',', default_value = "0005,0006")]
    views: Vec<String>,
    /// Integer box-downscale factor.
    #[arg(long, default_value_t = 4)]
    downscale: usize,
    /// Output folder (pair.json and one PNG per view).
    #[arg(long, default_value = "tests/fixtures/fountain-pair")]
    out: PathBuf,
}

#[derive(Debug, clap::Args)]
struct BuildArgs {
    /// Dataset id: a known scene (fountain-p11, herz-jesus-p8, castle-p19) takes its
    /// definition from trilab; any other id needs --citation.
    id: String,
    /// Folder with the images (NNNN.jpg or NNNN.png).
    #[arg(long)]
    images: PathBuf,
    /// Folder with the ground-truth cameras (NNNN.jpg.camera or NNNN.png.camera).
    #[arg(long)]
    cameras: PathBuf,
    /// The views, by image name (`0001,0002,0003`), or `all` for every camera file of
    /// --cameras. Default: the known scene's views, else all.
    #[arg(long)]
    views: Option<String>,
    /// Human-readable name. Default: the known scene's, else the id.
    #[arg(long)]
    name: Option<String>,
    /// Description of the scene and the files. Default: the known scene's, else derived
    /// from the name and the views.
    #[arg(long)]
    description: Option<String>,
    /// Whom to cite. Default: the known scene's; required for any other id.
    #[arg(long)]
    citation: Option<String>,
    /// Where the images and cameras come from ("... images and CAMERAS of ORIGIN").
    /// Default: the known scene's, else the folder holding --images.
    #[arg(long)]
    origin: Option<String>,
    /// Output folder; dataset.json and tracks.json are written there. Default: data/ID.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Method of the reference points.
    #[arg(long, default_value = "l2")]
    reference_method: String,
    /// Integer downscale factor applied before SIFT.
    #[arg(long, default_value_t = 2)]
    downscale: usize,
    /// Largest |Sampson residual| (pixels) of a kept match under the ground-truth cameras.
    #[arg(long, default_value_t = 2.0)]
    sampson_threshold_px: f64,
    /// Largest reprojection error (pixels) of a kept track's observations.
    #[arg(long, default_value_t = 2.0)]
    reprojection_threshold_px: f64,
}

impl BuildArgs {
    /// The scene to build: the known definition or the user's, with the given overrides.
    fn scene(&self) -> Result<SceneDefinition, CliError> {
        let views = match self.views.as_deref() {
            None => None,
            Some("all") => Some(camera_views(&self.cameras)?),
            Some(list) => Some(list.split(',').map(|v| v.trim().to_string()).collect()),
        };
        let mut scene = match known_scene(&self.id) {
            Some(known) => match views {
                Some(views) => known.with_views(views)?,
                None => known,
            },
            None => {
                let citation = self.citation.as_deref().ok_or_else(|| {
                    format!(
                        "dataset {} is not a known scene ({}): pass --citation",
                        self.id,
                        KNOWN_SCENE_IDS.join(", ")
                    )
                })?;
                let origin = self.origin.clone().unwrap_or_else(|| {
                    let folder = self.images.parent().unwrap_or(&self.images);
                    format!("the folder {}", folder.display())
                });
                let views = match views {
                    Some(views) => views,
                    None => camera_views(&self.cameras)?,
                };
                SceneDefinition::custom(&self.id, self.name.as_deref(), citation, &origin, views)?
            }
        };
        if let Some(name) = &self.name {
            if self.description.is_none() && *name != scene.name {
                scene.description = SceneDefinition::standard_description(name, &scene.views, None);
            }
            scene.name = name.clone();
        }
        if let Some(description) = &self.description {
            scene.description = description.clone();
        }
        if let Some(citation) = &self.citation {
            scene.citation = citation.clone();
        }
        if let Some(origin) = &self.origin {
            scene.origin = origin.clone();
        }
        Ok(scene)
    }
}

pub fn run(args: Args) -> Result<(), CliError> {
    match args.command {
        Command::List => {
            let mut table = String::new();
            for id in bundled_ids() {
                let dataset = bundled(id)?;
                table += &format!(
                    "{id:<14} {} views, {} tracks: {}\n",
                    dataset.cameras.len(),
                    dataset.tracks.len(),
                    dataset.info.name
                );
            }
            super::output::print_stdout(&table)
        }
        Command::Build(build) => run_build(build),
        Command::Fixture(fixture) => run_fixture(fixture),
    }
}

#[cfg(feature = "features")]
fn run_build(args: BuildArgs) -> Result<(), CliError> {
    use trilab::datasets::build::BuildOptions;
    use trilab::datasets::scene_build::build_scene;
    use trilab::features::{LOWE_RATIO, SiftOptions};

    let scene = args.scene()?;
    let options = BuildOptions {
        sift: SiftOptions {
            downscale: args.downscale,
            ..SiftOptions::default()
        },
        ratio: LOWE_RATIO,
        sampson_threshold_px: args.sampson_threshold_px,
        reprojection_threshold_px: args.reprojection_threshold_px,
        reference_method: args.reference_method.parse()?,
        pixel_decimals: 3,
    };
    let (dataset, tracks) = build_scene(&scene, &args.images, &args.cameras, &options, &mut |m| {
        eprintln!("{m}")
    })?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("data").join(&scene.id));
    std::fs::create_dir_all(&out)?;
    let dataset_path = out.join("dataset.json");
    std::fs::write(
        &dataset_path,
        serde_json::to_string_pretty(&dataset)? + "\n",
    )?;
    let tracks_path = out.join("tracks.json");
    std::fs::write(
        &tracks_path,
        trilab::datasets::format::tracks_to_json(&tracks)?,
    )?;
    eprintln!(
        "wrote {} and {} ({} tracks)",
        dataset_path.display(),
        tracks_path.display(),
        tracks.tracks.len()
    );
    Ok(())
}

#[cfg(feature = "features")]
fn run_fixture(args: FixtureArgs) -> Result<(), CliError> {
    use trilab::datasets::fixture::{FixtureView, PairFixture, downscaled_intrinsics};
    use trilab::datasets::format::ViewRecord;
    use trilab::datasets::strecha_folder::{image_path, read_camera};
    use trilab::features::GrayImage;
    use trilab::geometry::Camera;

    std::fs::create_dir_all(&args.out)?;
    let mut views = Vec::new();
    let mut image_size = [0, 0];
    for name in &args.views {
        let full = read_camera(&args.cameras, name)?.camera;
        let small =
            GrayImage::open(&image_path(&args.images, name)?)?.downscaled(args.downscale)?;
        image_size = [small.width, small.height];
        let file = format!("{name}.png");
        small.save_png(&args.out.join(&file))?;
        let camera = Camera::new(
            downscaled_intrinsics(full.intrinsics(), args.downscale),
            *full.cam_from_world(),
        )?;
        views.push(FixtureView {
            image: file,
            camera: ViewRecord::from_camera(name, &camera),
        });
    }
    let fixture = PairFixture {
        source: format!(
            "Fountain-P11 (Strecha et al., CVPR 2008) views {}, grey, box-downscaled by {}; \
            written by `trilab dataset fixture`",
            args.views.join(" and "),
            args.downscale
        ),
        downscale: args.downscale,
        image_size,
        views,
    };
    let path = args.out.join("pair.json");
    std::fs::write(&path, serde_json::to_string_pretty(&fixture)? + "\n")?;
    eprintln!("wrote {}", path.display());
    Ok(())
}

#[cfg(not(feature = "features"))]
fn run_fixture(args: FixtureArgs) -> Result<(), CliError> {
    let _ = args;
    Err(
        "writing a fixture needs image decoding: rebuild with `cargo build --features features`"
            .into(),
    )
}

#[cfg(not(feature = "features"))]
fn run_build(args: BuildArgs) -> Result<(), CliError> {
    let scene = args.scene()?;
    Err(format!(
        "building {} needs feature extraction: rebuild with `cargo build --features features`",
        scene.id
    )
    .into())
}
