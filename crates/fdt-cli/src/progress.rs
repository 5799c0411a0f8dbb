//! The `batch` command's front end: arguments, a progress bar, human or JSON messages.
//!
//! The work is [`fdt_build::batch::run`]; this module only reports it. On a terminal (and
//! without `--quiet` or `--message-format json`) an indicatif bar counts the models; elsewhere
//! nothing is drawn. Human messages go to standard error, JSON lines
//! ([`fdt_build::messages::Message`]) to standard output.

use clap::{Args, ValueEnum};
use fdt_build::Format;
use fdt_build::batch::{self, Event, RunOptions};
use fdt_build::manifest::{self, Batch, ModelOptions};
use fdt_build::messages::{DiagnosticMessage, Message, Status};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

/// How messages are printed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MessageFormat {
    /// Diagnostics rendered for people, on standard error.
    Human,
    /// One JSON object per line on standard output (see docs/build-integration.md).
    Json,
}

/// Arguments of `fdt-build batch`.
#[derive(Args, Debug)]
pub struct BatchArgs {
    /// A manifest (models.toml), or MODEL SEMANTICS pairs.
    #[arg(required = true, value_name = "MANIFEST | MODEL SEMANTICS...")]
    inputs: Vec<PathBuf>,
    /// With pairs: the folder the outputs go to (OUT_DIR/MESH_STEM.EXT).
    #[arg(long, default_value = ".")]
    out_dir: PathBuf,
    /// With pairs: the output formats, comma-separated (fdt, wrl, bt, vrml97, json).
    #[arg(long, value_delimiter = ',', default_value = "fdt")]
    format: Vec<String>,
    /// Models built at once (default: all cores). The outputs do not depend on it.
    #[arg(short = 'j', long)]
    jobs: Option<usize>,
    /// Rebuild even the models whose outputs are up to date.
    #[arg(long)]
    force: bool,
    /// Stop starting models after the first failure.
    #[arg(long)]
    fail_fast: bool,
    /// Write a make/ninja depfile listing every input the batch read.
    #[arg(long, value_name = "FILE")]
    depfile: Option<PathBuf>,
    /// How to print diagnostics and results.
    #[arg(long, value_enum, default_value = "human")]
    message_format: MessageFormat,
    /// Print nothing but errors (no progress bar).
    #[arg(short, long)]
    quiet: bool,
}

fn plan(a: &BatchArgs) -> Result<Batch, (i32, Vec<DiagnosticMessage>, String)> {
    if a.inputs.len() == 1 {
        let mut sources = fdt_diag::SourceMap::new();
        return manifest::load_manifest(&a.inputs[0], &mut sources).map_err(|e| match e {
            Ok(diags) => {
                let n = diags.error_count();
                (
                    1,
                    diags
                        .iter()
                        .map(|d| DiagnosticMessage::new(d, &sources))
                        .collect(),
                    format!(
                        "the manifest has {n} error{}",
                        if n == 1 { "" } else { "s" }
                    ),
                )
            }
            Err(m) => (2, Vec::new(), m),
        });
    }
    if !a.inputs.len().is_multiple_of(2) {
        return Err((
            2,
            Vec::new(),
            "give one manifest, or MODEL SEMANTICS pairs (an even number of paths)".to_string(),
        ));
    }
    let formats = a
        .format
        .iter()
        .map(|f| {
            f.parse::<Format>()
                .map_err(|e| (2, Vec::new(), e.to_string()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let pairs: Vec<(PathBuf, PathBuf)> = a
        .inputs
        .chunks(2)
        .map(|c| (c[0].clone(), c[1].clone()))
        .collect();
    let options = ModelOptions {
        faps: None,
        high_level: true,
    };
    Batch::from_pairs(&pairs, &a.out_dir, &formats, &options).map_err(|m| (2, Vec::new(), m))
}

/// Runs `fdt-build batch`; returns the exit code (0 all built or fresh, 1 a model failed,
/// 2 a usage or I/O error).
pub fn run(a: &BatchArgs) -> i32 {
    let json = a.message_format == MessageFormat::Json;
    let out = Mutex::new(std::io::stdout());
    let emit = |m: &Message| {
        if let Ok(mut o) = out.lock() {
            let _ = writeln!(o, "{}", m.to_line());
            let _ = o.flush();
        }
    };
    let batch = match plan(a) {
        Ok(b) => b,
        Err((code, diags, msg)) => {
            if json {
                for d in diags {
                    emit(&Message::Diagnostic {
                        model: String::new(),
                        diagnostic: d,
                    });
                }
                emit(&Message::BatchFinished {
                    success: false,
                    built: 0,
                    fresh: 0,
                    failed: 0,
                    skipped: 0,
                });
            } else {
                for d in &diags {
                    eprint!("{}", d.rendered);
                }
            }
            eprintln!("error: {msg}");
            return code;
        }
    };
    let opts = RunOptions {
        jobs: a.jobs.unwrap_or_else(|| RunOptions::default().jobs).max(1),
        force: a.force,
        fail_fast: a.fail_fast,
    };
    let bar = ProgressBar::with_draw_target(
        Some(batch.models.len() as u64),
        if !json && !a.quiet && std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    if let Ok(style) =
        ProgressStyle::with_template("{spinner} [{elapsed}] {bar:30} {pos}/{len} {wide_msg}")
    {
        bar.set_style(style);
    }
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    let start = Instant::now();
    let quiet = a.quiet;
    let on_event = |e: Event<'_>| match e {
        Event::Started { name, .. } => bar.set_message(format!("building {name}")),
        Event::Finished { report, .. } => {
            bar.inc(1);
            if json {
                for d in &report.diagnostics {
                    emit(&Message::Diagnostic {
                        model: report.name.clone(),
                        diagnostic: d.clone(),
                    });
                }
                emit(&Message::ModelFinished {
                    model: report.name.clone(),
                    status: report.status,
                    outputs: report.outputs.clone(),
                    inputs: report.inputs.clone(),
                    error: report.error.clone(),
                    duration_ms: report.duration.as_millis() as u64,
                });
                return;
            }
            let mut text = String::new();
            for d in &report.diagnostics {
                if !quiet || d.is_error() {
                    text.push_str(&d.rendered);
                }
            }
            match report.status {
                Status::Failed => text.push_str(&format!(
                    "error: {} failed: {}\n",
                    report.name,
                    report.error.as_deref().unwrap_or("unknown error")
                )),
                _ if quiet => {}
                Status::Built => text.push_str(&format!(
                    "   built {} ({:.2} s)\n",
                    report.name,
                    report.duration.as_secs_f64()
                )),
                Status::Fresh => text.push_str(&format!("   fresh {}\n", report.name)),
                Status::Skipped => text.push_str(&format!("skipped {}\n", report.name)),
            }
            bar.suspend(|| eprint!("{text}"));
        }
    };
    let report = batch::run(&batch, &opts, &on_event);
    bar.finish_and_clear();
    let mut code = report.exit_code();
    if let Some(dep) = &a.depfile {
        let outputs: Vec<PathBuf> = batch.all_outputs().map(|p| p.to_path_buf()).collect();
        let mut inputs = report.inputs();
        if let Some(m) = &batch.manifest {
            inputs.insert(0, m.clone());
        }
        if let Err(e) = fdt_build::depfile::write(dep, &outputs, &inputs) {
            eprintln!("error: cannot write {}: {e}", dep.display());
            code = code.max(2);
        }
    }
    let (built, fresh, failed, skipped) = (
        report.count(Status::Built),
        report.count(Status::Fresh),
        report.count(Status::Failed),
        report.count(Status::Skipped),
    );
    if json {
        emit(&Message::BatchFinished {
            success: report.success(),
            built,
            fresh,
            failed,
            skipped,
        });
    } else if !a.quiet || failed > 0 {
        eprintln!(
            "batch: {built} built, {fresh} fresh, {failed} failed{} in {:.2} s (-j {})",
            if skipped > 0 {
                format!(", {skipped} skipped")
            } else {
                String::new()
            },
            start.elapsed().as_secs_f64(),
            opts.jobs
        );
    }
    code
}

/// A spinner on standard error for one long build, drawn only on a terminal and without
/// `quiet`; finish it with [`ProgressBar::finish_and_clear`].
pub fn spinner(quiet: bool, message: &str) -> ProgressBar {
    let target = if !quiet && std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(None, target);
    if let Ok(style) = ProgressStyle::with_template("{spinner} [{elapsed}] {msg}") {
        bar.set_style(style);
    }
    bar.set_message(message.to_string());
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    bar
}
