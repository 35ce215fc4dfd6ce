//! Every writer of `trilab::io` on one COLMAP model, for readers that are not trilab's
//! (scripts/io-roundtrip.sh checks the output with pycolmap, plyfile and Python's csv).
//!
//! Run: `cargo run --example io_export -- MODEL_DIR OUT_DIR`. It reads MODEL_DIR
//! (cameras, images, points3D; text or binary) and writes into OUT_DIR: `text/` (the
//! three text files), `model.zip` (the same three files), `points.ply` (binary),
//! `points_ascii.ply` and `points.csv`, one vertex or row per 3D point with its COLMAP
//! reprojection error.

use std::error::Error;
use std::path::PathBuf;

use trilab::io::colmap::{read_model_dir, write_text, write_zip};
use trilab::io::{CsvRow, PlyPoint, write_csv, write_ply};

fn main() -> Result<(), Box<dyn Error>> {
    let mut args = std::env::args_os().skip(1);
    let (Some(model_dir), Some(out_dir)) = (args.next(), args.next()) else {
        return Err("usage: io_export MODEL_DIR OUT_DIR".into());
    };
    let (model_dir, out_dir) = (PathBuf::from(model_dir), PathBuf::from(out_dir));
    let model = read_model_dir(&model_dir)?;

    let text = write_text(&model);
    std::fs::create_dir_all(out_dir.join("text"))?;
    std::fs::write(out_dir.join("text/cameras.txt"), &text.cameras)?;
    std::fs::write(out_dir.join("text/images.txt"), &text.images)?;
    std::fs::write(out_dir.join("text/points3D.txt"), &text.points3d)?;
    std::fs::write(out_dir.join("model.zip"), write_zip(&model)?)?;

    let vertices: Vec<PlyPoint> = model
        .points
        .iter()
        .map(|p| PlyPoint {
            x: p.xyz[0],
            y: p.xyz[1],
            z: p.xyz[2],
            error: p.error,
        })
        .collect();
    std::fs::write(out_dir.join("points.ply"), write_ply(&vertices, 0, false))?;
    std::fs::write(
        out_dir.join("points_ascii.ply"),
        write_ply(&vertices, 0, true),
    )?;

    let ids: Vec<String> = model
        .points
        .iter()
        .map(|p| p.point3d_id.to_string())
        .collect();
    let rows = model.points.iter().zip(&ids).map(|(p, id)| CsvRow {
        id: Some(id),
        method: "colmap",
        position: Some(p.xyz),
        status: "ok",
        parallax_deg: None,
        mean_reprojection_error_px: Some(p.error),
    });
    std::fs::write(out_dir.join("points.csv"), write_csv(rows))?;
    println!(
        "{}: {} cameras, {} images, {} points written to {}",
        model_dir.display(),
        model.cameras.len(),
        model.images.len(),
        model.points.len(),
        out_dir.display()
    );
    Ok(())
}
