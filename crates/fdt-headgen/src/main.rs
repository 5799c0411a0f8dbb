//! `fdt-headgen`: writes the reference head (VRML97) made from the MediaPipe face.
//!
//! Usage: `fdt-headgen <mediapipe-face.obj> -o <reference-head.wrl>` (`-o -` or no `-o`:
//! standard output). The output is the same bytes on every run.

use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut input = None;
    let mut output = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "-o" | "--output" => output = it.next().cloned(),
            "-h" | "--help" => {
                println!("usage: fdt-headgen <mediapipe-face.obj> [-o <reference-head.wrl>]");
                return ExitCode::SUCCESS;
            }
            _ if input.is_none() => input = Some(a.clone()),
            _ => {
                eprintln!(
                    "error: unexpected argument `{a}`\nusage: fdt-headgen <face.obj> -o <head.wrl>"
                );
                return ExitCode::from(2);
            }
        }
    }
    let Some(input) = input else {
        eprintln!(
            "error: no input face given\nusage: fdt-headgen <mediapipe-face.obj> -o <reference-head.wrl>"
        );
        return ExitCode::from(2);
    };
    let text = match std::fs::read_to_string(&input) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read {input}: {e}");
            return ExitCode::from(2);
        }
    };
    let wrl = match fdt_headgen::generate(&text) {
        Ok(w) => w,
        Err(e) => {
            eprintln!("error: {input}: {e}");
            return ExitCode::from(1);
        }
    };
    match output.as_deref() {
        None | Some("-") => print!("{wrl}"),
        Some(path) => {
            // Write next to the target and rename, so a failed run leaves no partial file.
            if let Err(e) = fdt_headgen::atomic::write_atomic(Path::new(path), wrl.as_bytes()) {
                eprintln!("error: cannot write {path}: {e}");
                return ExitCode::from(2);
            }
        }
    }
    ExitCode::SUCCESS
}
