//! The `fdt-build` command line.

use clap::{Args, Parser, Subcommand};
use fdt_build::{Failure, Format, Session};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

mod compiled;
mod fold_explain;
mod generate;
mod play;
mod progress;
mod render_cmd;
mod report_cmd;

/// Compile MPEG-4 FaceDefTables for a face mesh.
///
/// Reads a face model (VRML97 .wrl/.wrl.gz/.wrz, OBJ, glTF .gltf/.glb) and its semantics.toml,
/// models every FAP and writes the tables: .fdt, MPEG-4 BIFS-text/VRML (.wrl, .bt), JSON, glTF.
#[derive(Parser, Debug)]
#[command(
    name = "fdt-build",
    version,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    build: BuildArgs,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Read and validate a model and its semantics; print every diagnostic and a summary.
    Check(CheckArgs),
    /// Summarise an output file (.fdt, .wrl, .bt, .json, .glb, .gltf).
    Inspect(InspectArgs),
    /// Play a .fap stream on a model: animated glTF (.glb/.gltf) or a directory of OBJ frames.
    Play(play::PlayArgs),
    /// Draw the neutral face, the six expressions and the 14 visemes as PNG, with a montage.
    Render(render_cmd::RenderArgs),
    /// Measure a model's tables against the bar: a self-contained HTML page or JSON, with gating.
    Report(report_cmd::ReportArgs),
    /// Which FAPs move one vertex, with what weight and why.
    Explain(report_cmd::ExplainArgs),
    /// Build many models (a manifest, or MODEL SEMANTICS pairs) in parallel and incrementally.
    Batch(progress::BatchArgs),
    /// Generate shell completions or man pages.
    #[command(hide = true)]
    Generate(generate::GenerateArgs),
}

#[derive(Args, Debug)]
struct BuildArgs {
    /// The face model (.wrl, .wrl.gz, .wrz, .obj, .gltf, .glb).
    #[arg(required = true)]
    model: Option<PathBuf>,
    /// The semantics file (semantics.toml).
    #[arg(required = true)]
    semantics: Option<PathBuf>,
    /// Output file; `-` writes a text format to standard output.
    #[arg(short, long, required = true)]
    output: Option<PathBuf>,
    /// Output format: fdt, wrl, bt, vrml97, json, glb, gltf (default: from the output's extension).
    #[arg(long)]
    format: Option<String>,
    /// Worker threads for modelling (default: all cores). The output does not depend on it.
    #[arg(short = 'j', long)]
    threads: Option<usize>,
    /// Print nothing but errors.
    #[arg(short, long)]
    quiet: bool,
    /// Also print the modelers' notes (interval borders chosen, pivots inserted, FAPs left out).
    #[arg(short, long)]
    verbose: bool,
    /// Write a make/ninja depfile listing every input the build read.
    #[arg(long, value_name = "FILE")]
    depfile: Option<PathBuf>,
    /// Also write the region coverage and validation report (.html, or .json); a failed
    /// check makes the build exit 1 (after writing its outputs).
    #[arg(long, value_name = "FILE")]
    report: Option<PathBuf>,
    /// With --report: also play this FAP stream (.fap) on the tables (repeatable; check
    /// `stream-flips`).
    #[arg(long, value_name = "FAP", requires = "report")]
    report_fap: Vec<PathBuf>,
    #[command(flatten)]
    gate: report_cmd::GateArgs,
}

#[derive(Args, Debug)]
struct CheckArgs {
    /// The face model.
    model: PathBuf,
    /// The semantics file.
    semantics: PathBuf,
    /// Summary format: text or json.
    #[arg(long, default_value = "text")]
    format: String,
}

#[derive(Args, Debug)]
struct InspectArgs {
    /// The file to summarise.
    file: PathBuf,
    /// Summary format: text or json.
    #[arg(long, default_value = "text")]
    format: String,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let code = match cli.command {
        Some(Command::Check(a)) => check(&a),
        Some(Command::Inspect(a)) => inspect(&a),
        Some(Command::Play(a)) => play::run(&a),
        Some(Command::Render(a)) => render_cmd::run(&a),
        Some(Command::Batch(a)) => progress::run(&a),
        Some(Command::Report(a)) => report_cmd::run(&a),
        Some(Command::Explain(a)) => report_cmd::explain(&a),
        Some(Command::Generate(a)) => generate::run(&a, <Cli as clap::CommandFactory>::command()),
        None => build(&cli.build),
    };
    ExitCode::from(code as u8)
}

/// Prints a usage or I/O error and returns exit code 2.
fn usage_error(msg: &str) -> i32 {
    eprintln!("error: {msg}");
    2
}

/// Writes `text` to standard output and returns `code`; 2 if the write fails. A reader that
/// closed the pipe early (`| head`) is not a failure.
fn emit(text: &str, code: i32) -> i32 {
    write_stdout(text.as_bytes()).map_or_else(|failed| failed, |()| code)
}

/// Writes `bytes` to standard output; `Err` carries the exit code of a write that failed. A
/// reader that stops early (`| head`) took what it wanted: not an error.
fn write_stdout(bytes: &[u8]) -> Result<(), i32> {
    stdout_all(bytes).map_err(|e| usage_error(&format!("cannot write to standard output: {e}")))
}

/// Writes `bytes` to standard output and flushes it; a reader that stops early (`| head`) is
/// not an error.
fn stdout_all(bytes: &[u8]) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(bytes).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r,
    }
}

fn print_diagnostics(session: &Session, quiet: bool) {
    let mut err = std::io::stderr().lock();
    for d in session.diagnostics.iter() {
        if quiet && !d.is_error() {
            continue;
        }
        let _ = err.write_all(session.sources.render(d).as_bytes());
    }
}

fn report_failure(session: &Session, f: &Failure, quiet: bool) -> i32 {
    print_diagnostics(session, quiet);
    match f {
        Failure::Io(m) | Failure::Output(m) => eprintln!("error: {m}"),
        Failure::Invalid => {
            let n = session.diagnostics.error_count();
            eprintln!(
                "error: the input has {n} error{}; no output written",
                if n == 1 { "" } else { "s" }
            );
        }
    }
    f.exit_code()
}

fn parse_format(name: &str) -> Result<Format, String> {
    name.parse::<Format>().map_err(|e| e.to_string())
}

fn build(a: &BuildArgs) -> i32 {
    let (Some(model), Some(semantics), Some(output)) = (&a.model, &a.semantics, &a.output) else {
        return usage_error("usage: fdt-build MODEL SEMANTICS -o OUTPUT");
    };
    let to_stdout = output.as_os_str() == "-";
    let format = match (&a.format, to_stdout) {
        (Some(f), _) => match parse_format(f) {
            Ok(f) => f,
            Err(e) => return usage_error(&e),
        },
        (None, true) => Format::Json,
        (None, false) => match Format::from_path(output) {
            Some(f) => f,
            None => {
                return usage_error(&format!(
                    "cannot tell the output format from `{}`; give an extension (.fdt, .wrl, .bt, .json, .glb, .gltf) or --format",
                    output.display()
                ));
            }
        },
    };
    if to_stdout && !format.is_text() {
        return usage_error(&format!(
            "{} is a binary format; write it to a file, not to standard output",
            format.name()
        ));
    }
    let gate_and_format = match &a.report {
        Some(path) => match (a.gate.gate(), report_cmd::format_of(path, None)) {
            (Ok(g), Ok(f)) => Some((path, g, f)),
            (Err(e), _) | (_, Err(e)) => return usage_error(&e),
        },
        None => None,
    };
    let mut session = Session::new();
    let model = match fdt_build::load_model(&mut session, model, semantics) {
        Ok(m) => m,
        Err(f) => return report_failure(&session, &f, a.quiet),
    };
    // Read before the compile, so that a broken stream writes no output.
    let streams = match report_cmd::load_streams(&mut session, &a.report_fap) {
        Ok(s) => s,
        Err(f) => return report_failure(&session, &f, a.quiet),
    };
    let opts = fdt_build::CompileOptions {
        threads: a.threads,
        // Only a report reads why each vertex moves; the tables are the same without it.
        provenance: a.report.is_some(),
        ..fdt_build::CompileOptions::default()
    };
    let spin = progress::spinner(a.quiet, &format!("modelling {}", model.name));
    let compiled = fdt_build::compile(&model, &opts);
    spin.finish_and_clear();
    let size = if to_stdout {
        let bytes = match fdt_build::render_output(&model, &compiled, format) {
            Ok(b) => b,
            Err(f) => return report_failure(&session, &f, a.quiet),
        };
        print_diagnostics(&session, a.quiet);
        if let Err(failed) = write_stdout(&bytes) {
            return failed;
        }
        bytes.len() as u64
    } else {
        match fdt_build::write_output(&model, &compiled, format, output, [0; 32]) {
            Ok(n) => {
                print_diagnostics(&session, a.quiet);
                n
            }
            Err(f) => return report_failure(&session, &f, a.quiet),
        }
    };
    if let Some(dep) = &a.depfile
        && let Err(e) =
            fdt_build::depfile::write(dep, std::slice::from_ref(output), &session.inputs)
    {
        return usage_error(&format!("cannot write {}: {e}", dep.display()));
    }
    if a.verbose && !a.quiet {
        for n in &compiled.notes {
            match n.fap {
                Some(f) if !n.message.starts_with("FAP ") => {
                    eprintln!("note: FAP {f}: {}", n.message)
                }
                _ => eprintln!("note: {}", n.message),
            }
        }
    }
    if !a.quiet && !to_stdout {
        let implemented = compiled.coverage.iter().filter(|c| c.implemented).count();
        eprintln!(
            "wrote {} ({} bytes, {}): {} tables, {implemented} of {} FAPs implemented",
            output.display(),
            size,
            format.name(),
            compiled.tables.tables.len(),
            compiled.coverage.len(),
        );
    }
    if let Some((path, gate, format)) = gate_and_format {
        return match report_cmd::write_report(
            &model, &compiled, &gate, &streams, path, format, a.quiet,
        ) {
            Ok(false) => 0,
            Ok(true) => 1,
            Err(f) => report_failure(&session, &f, a.quiet),
        };
    }
    0
}

fn check(a: &CheckArgs) -> i32 {
    let json = match a.format.as_str() {
        "text" => false,
        "json" => true,
        other => return usage_error(&format!("unknown --format `{other}`; use text or json")),
    };
    let mut session = Session::new();
    let result = fdt_build::load_model(&mut session, &a.model, &a.semantics);
    if json {
        let summary = result
            .as_ref()
            .ok()
            .map(|m| fdt_semantics::summary(m, &session.diagnostics));
        let diags: Vec<serde_json::Value> = session
            .diagnostics
            .iter()
            .map(|d| {
                let loc = d.labels.first().map(|l| session.sources.location(l));
                serde_json::json!({
                    "severity": d.severity,
                    "code": d.code,
                    "message": d.message,
                    "location": loc,
                    "help": d.help,
                    "rendered": session.sources.render(d),
                })
            })
            .collect();
        let doc = serde_json::json!({
            "schema": "fdt-build/check",
            "version": 1,
            "ok": result.is_ok(),
            "diagnostics": diags,
            "summary": summary,
        });
        let code = match result {
            Ok(_) => 0,
            Err(f) => f.exit_code(),
        };
        let text = serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n";
        return emit(&text, code);
    }
    match result {
        Ok(model) => {
            print_diagnostics(&session, false);
            emit(
                &fdt_semantics::summary(&model, &session.diagnostics).to_string(),
                0,
            )
        }
        Err(f) => report_failure(&session, &f, false),
    }
}

fn inspect(a: &InspectArgs) -> i32 {
    let json = match a.format.as_str() {
        "text" => false,
        "json" => true,
        other => return usage_error(&format!("unknown --format `{other}`; use text or json")),
    };
    match fdt_formats::inspect::inspect(Path::new(&a.file)) {
        Ok(s) => {
            let text = if json {
                serde_json::to_string_pretty(&s).unwrap_or_default() + "\n"
            } else {
                s.to_string()
            };
            emit(&text, 0)
        }
        Err(e) => {
            // A file with errors comes back as rendered diagnostics, which carry their own
            // `error[code]:` heading; anything else is one line that needs it.
            let msg = e.to_string();
            if msg.starts_with("error") {
                eprintln!("{}", msg.trim_end());
            } else {
                eprintln!("error: {msg}");
            }
            e.exit_code()
        }
    }
}
