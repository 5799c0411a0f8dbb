//! `fdt-headgen-pictures`: pictures of the shipped models with their feature points marked
//! and labelled (see `fdt_headgen::pictures`).
//!
//! Usage: `fdt-headgen-pictures [--root <repo>] [-o <dir>]` (defaults: `.` and
//! `docs/img/models`). The output is the same bytes on every run.

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut root = PathBuf::from(".");
    let mut out = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--root" => root = it.next().map(PathBuf::from).unwrap_or(root),
            "-o" | "--out-dir" => out = it.next().map(PathBuf::from),
            _ => {
                eprintln!("usage: fdt-headgen-pictures [--root <repo>] [-o <dir>]");
                return ExitCode::from(2);
            }
        }
    }
    let out = out.unwrap_or_else(|| root.join("docs/img/models"));
    let files = match fdt_headgen::pictures::render_all(&root) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    if let Err(e) = std::fs::create_dir_all(&out) {
        eprintln!("error: cannot create {}: {e}", out.display());
        return ExitCode::from(2);
    }
    for (name, png) in files {
        let path = out.join(name);
        // Whole or not at all: an interrupted run must not leave a truncated picture.
        if let Err(e) = fdt_headgen::atomic::write_atomic(&path, &png) {
            eprintln!("error: cannot write {}: {e}", path.display());
            return ExitCode::from(2);
        }
        println!("wrote {}", path.display());
    }
    ExitCode::SUCCESS
}
