//! `fdt-bench-faces DIR [SIZE…]`: writes the benchmark faces (OBJ, VRML97) and the shipped
//! `semantics.toml` into DIR, for runs of the release `fdt-build` under `/usr/bin/time -v`.
//! Sizes are labels of `fdt_bench::face::SIZES` (`5k 30k 50k 500k 2M`); all when none is given.

use fdt_bench::face::{BaseFace, SIZES};
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let Some(dir) = args.next().map(PathBuf::from) else {
        eprintln!("usage: fdt-bench-faces DIR [SIZE…]   (sizes: 5k 30k 50k 500k 2M)");
        return ExitCode::from(2);
    };
    let labels: Vec<String> = args.collect();
    let sizes: Vec<(&str, u64)> = SIZES
        .iter()
        .copied()
        .filter(|(l, _)| labels.is_empty() || labels.iter().any(|w| w.eq_ignore_ascii_case(l)))
        .collect();
    if sizes.is_empty() {
        eprintln!("error: no known size among {labels:?} (sizes: 5k 30k 50k 500k 2M)");
        return ExitCode::from(2);
    }
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("error: cannot create {}: {e}", dir.display());
        return ExitCode::from(2);
    }
    let base = match BaseFace::load() {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    for (label, target) in sizes {
        match base
            .near(label, target)
            .and_then(|f| Ok((f.write_files(&dir)?, f)))
        {
            Ok((files, face)) => println!(
                "{label}: {} vertices, {} triangles (k = {}): {} {}",
                face.vertex_count(),
                face.triangle_count(),
                face.segments,
                files.obj.display(),
                files.wrl.display()
            ),
            Err(e) => {
                eprintln!("error: {label}: {e}");
                return ExitCode::from(1);
            }
        }
    }
    ExitCode::SUCCESS
}
