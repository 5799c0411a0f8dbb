//! `fdt-build render` and the PNG frames of `play --png`.

use std::path::Path;

use fdt_build::Failure;
use fdt_scene::Scene;
use fdt_table::{Evaluator, FapValues};

/// Draws every frame as `frame_0000.png`, … into `dir`, and `contact-sheet.png`.
pub fn write_frame_pngs(
    _scene: &Scene,
    _ev: &Evaluator,
    _frames: &[FapValues],
    _title: &str,
    _dir: &Path,
    _size: u32,
) -> Result<(), Failure> {
    Err(Failure::Output("--png is not available yet".into()))
}

/// Arguments of `fdt-build render`.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// The face model.
    pub model: std::path::PathBuf,
    /// The semantics file.
    pub semantics: std::path::PathBuf,
    /// Output directory for the pictures.
    #[arg(short, long)]
    pub output: std::path::PathBuf,
    /// Picture height in pixels.
    #[arg(long, default_value_t = 256)]
    pub size: u32,
    /// Worker threads for modelling (default: all cores).
    #[arg(short = 'j', long)]
    pub threads: Option<usize>,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Runs `render`; returns the exit code.
pub fn run(_a: &RenderArgs) -> i32 {
    eprintln!("error: render is not available yet");
    1
}
