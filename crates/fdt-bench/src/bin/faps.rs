//! `fdt-bench-faps MODEL SEMANTICS [FAP...]`: compiles each low-level FAP alone, on one thread
//! and without visemes or expressions, and prints the time each takes and the entries of its
//! table. Where the whole compile's cost goes, FAP by FAP, and how each FAP's cost grows from
//! one face size to the next (run it on two sizes). With no FAP given: every FAP 3..=68.

use fdt_bench::stages;
use fdt_build::CompileOptions;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let (Some(model), Some(semantics)) = (args.next(), args.next()) else {
        eprintln!("usage: fdt-bench-faps MODEL SEMANTICS [FAP...]");
        return ExitCode::from(2);
    };
    let mut faps = Vec::new();
    for a in args {
        match a.parse::<u8>() {
            Ok(n) if (3..=68).contains(&n) => faps.push(n),
            _ => {
                eprintln!("error: `{a}` is not a low-level FAP number (3 to 68)");
                return ExitCode::from(2);
            }
        }
    }
    if faps.is_empty() {
        faps = (3..=68).collect();
    }
    let model = match stages::load(&PathBuf::from(model), &PathBuf::from(semantics)) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    println!("| FAP | time (s) | entries |");
    println!("|---:|---:|---:|");
    let mut total = 0.0;
    for fap in faps {
        let opts = CompileOptions {
            faps: Some(vec![fap]),
            high_level: false,
            threads: Some(1),
        };
        let start = Instant::now();
        let compiled = fdt_build::compile(&model, &opts);
        let secs = start.elapsed().as_secs_f64();
        total += secs;
        let entries: usize = compiled
            .tables
            .tables
            .iter()
            .flat_map(|t| &t.meshes)
            .map(|m| m.indices.len())
            .sum();
        println!("| {fap} | {secs:.3} | {entries} |");
    }
    println!("| all | {total:.3} | |");
    ExitCode::SUCCESS
}
