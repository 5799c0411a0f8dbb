//! `fdt-bench-peak [SIZE] [DIR]`: every stage once on one benchmark face (default `2M`), with
//! the wall time and the heap peak of each stage (a counting global allocator), and the peak
//! of a whole `fdt-build MODEL SEMANTICS -o OUT.fdt` run against its input and output sizes.
//! The face's files go to DIR (a temporary folder when not given).

use fdt_bench::alloc::{self, CountingAlloc};
use fdt_bench::face::{BaseFace, SIZES};
use fdt_bench::stages;
use std::path::PathBuf;
use std::process::ExitCode;

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

fn mb(bytes: usize) -> f64 {
    bytes as f64 / 1e6
}

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let label = args.next().unwrap_or_else(|| "2M".into());
    let Some(&(label, target)) = SIZES.iter().find(|(l, _)| l.eq_ignore_ascii_case(&label)) else {
        eprintln!("error: unknown size `{label}` (sizes: 5k 30k 50k 500k 2M)");
        return ExitCode::from(2);
    };
    let tmp;
    let dir = match args.next() {
        Some(d) => PathBuf::from(d),
        None => match tempfile::tempdir() {
            Ok(t) => {
                tmp = t;
                tmp.path().to_path_buf()
            }
            Err(e) => {
                eprintln!("error: no temporary folder: {e}");
                return ExitCode::from(2);
            }
        },
    };
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("error: cannot create {}: {e}", dir.display());
        return ExitCode::from(2);
    }
    let run = || -> Result<(), fdt_bench::face::FaceError> {
        let files = {
            let base = BaseFace::load()?;
            let face = base.near(label, target)?;
            println!(
                "face {label}: {} vertices, {} triangles (k = {})",
                face.vertex_count(),
                face.triangle_count(),
                face.segments
            );
            face.write_files(&dir)?
        };
        let baseline = alloc::live();
        println!("heap live before the stages: {:.1} MB", mb(baseline));
        println!("| stage | time (s) | bytes (MB) | heap peak (MB) |");
        println!("|---|---:|---:|---:|");
        for s in stages::run_once(&files, &dir)? {
            println!(
                "| {} | {:.3} | {:.1} | {:.1} |",
                s.stage,
                s.time.as_secs_f64(),
                mb(s.bytes),
                mb(s.peak_heap)
            );
        }
        // The whole build as `fdt-build` runs it without a report: load, compile (no
        // provenance vertex lists), stream the .fdt into its file.
        let before = alloc::live();
        alloc::reset_peak();
        let model = stages::load(&files.obj, &files.semantics)?;
        let opts = fdt_build::CompileOptions {
            provenance: false,
            ..stages::compile_options(None)
        };
        let compiled = fdt_build::compile(&model, &opts);
        let out = dir.join("build.fdt");
        let written =
            fdt_build::write_output(&model, &compiled, fdt_build::Format::Fdt, &out, [0; 32])
                .map_err(|f| fdt_bench::face::FaceError::Model(format!("{f:?}")))?;
        let peak = alloc::peak().saturating_sub(before);
        let input = std::fs::metadata(&files.obj)
            .map(|m| m.len() as usize)
            .unwrap_or(0);
        let written = written as usize;
        println!(
            "build to .fdt: heap peak {:.1} MB = {:.2} × (input {:.1} MB + output {:.1} MB)",
            mb(peak),
            peak as f64 / (input + written) as f64,
            mb(input),
            mb(written)
        );
        Ok(())
    };
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
