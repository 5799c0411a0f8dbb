//! `fdt-bench-faps MODEL SEMANTICS [FAP...]`: compiles each low-level FAP alone, on one thread
//! and without visemes or expressions, and prints the time each takes and the entries of its
//! table. Where the whole compile's cost goes, FAP by FAP, and how each FAP's cost grows from
//! one face size to the next (run it on two sizes). With no FAP given: every FAP 3..=68.
//! Times are CPU seconds of the process (user + system, from `/proc/self/stat` where there is
//! one) beside the wall time: on a shared machine the CPU time is the steadier measure.

use fdt_bench::stages;
use fdt_build::CompileOptions;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// User + system CPU seconds of this process, where `/proc/self/stat` says (Linux).
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which may hold spaces) in parentheses.
    let rest = stat.get(stat.rfind(')')? + 1..)?;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    // utime and stime are fields 14 and 15 of the whole line: 12 and 13 after the name.
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    // Clock ticks: 100 per second on every Linux configuration in use.
    Some((utime + stime) / 100.0)
}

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
    println!("| FAP | wall (s) | CPU (s) | entries | borders |");
    println!("|---:|---:|---:|---:|---:|");
    let (mut total, mut total_cpu) = (0.0, 0.0);
    for fap in faps {
        let opts = CompileOptions {
            faps: Some(vec![fap]),
            high_level: false,
            threads: Some(1),
            provenance: false,
        };
        let (start, cpu0) = (Instant::now(), cpu_seconds());
        let compiled = fdt_build::compile(&model, &opts);
        let secs = start.elapsed().as_secs_f64();
        let cpu = cpu_seconds().zip(cpu0).map_or(f64::NAN, |(b, a)| b - a);
        total += secs;
        total_cpu += cpu;
        let entries: usize = compiled
            .tables
            .tables
            .iter()
            .flat_map(|t| &t.meshes)
            .map(|m| m.indices.len())
            .sum();
        let borders = compiled
            .tables
            .tables
            .iter()
            .flat_map(|t| &t.meshes)
            .map(|m| m.borders.len())
            .max()
            .unwrap_or(0);
        println!("| {fap} | {secs:.3} | {cpu:.2} | {entries} | {borders} |");
    }
    println!("| all | {total:.3} | {total_cpu:.2} | | |");
    ExitCode::SUCCESS
}
