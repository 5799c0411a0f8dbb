//! `fdt-build report`, `fdt-build explain` and the `--report` of a build: thin glue over the
//! `fdt-report` crate (argument parsing, writing, exit codes).

use std::io::Write;
use std::path::{Path, PathBuf};

use fdt_build::{Failure, Session};
use fdt_model::Compiled;
use fdt_report::streams::Stream;
use fdt_report::{Gate, Severity};
use fdt_semantics::FaceModel;

/// The gating options shared by `report` and a build with `--report`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct GateArgs {
    /// Fail (exit 1) when this check fails: a check name, or `warnings` for every warning
    /// (repeatable). Checks: fp-accuracy, fp-reach, fp-surface, locality, leakage, flips,
    /// surface-departure, mirror, high-level-flips, stream-flips, missing-fp, not-implemented.
    #[arg(long, value_name = "CHECK")]
    pub deny: Vec<String>,
    /// Report this check as a warning (repeatable).
    #[arg(long, value_name = "CHECK")]
    pub warn: Vec<String>,
    /// Report this check as a note only; it never fails (repeatable).
    #[arg(long, value_name = "CHECK")]
    pub allow: Vec<String>,
    /// Largest FP error and across-axis movement, a fraction of the FAP's displacement.
    #[arg(long, value_name = "FRACTION", default_value_t = 0.01)]
    pub max_fp_error: f64,
    /// Largest distance of a sliding FP from the surface, a fraction of the displacement.
    #[arg(long, value_name = "FRACTION", default_value_t = 0.01)]
    pub max_fp_surface: f64,
    /// Largest surface departure of a sliding vertex, a fraction of the displacement.
    #[arg(long, value_name = "FRACTION", default_value_t = 0.01)]
    pub max_departure: f64,
    /// Largest left/right mirror error, a fraction of the displacement.
    #[arg(long, value_name = "FRACTION", default_value_t = 0.01)]
    pub max_mirror_error: f64,
    /// Most triangle flips allowed at a range end, in a viseme/expression, or over a stream.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub max_flips: usize,
    /// Most vertices allowed to move outside a FAP's region.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub max_outside: usize,
    /// Most vertices allowed to move across an opening.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub max_leaked: usize,
}

impl GateArgs {
    /// The gate these options describe.
    pub fn gate(&self) -> Result<Gate, String> {
        let mut g = Gate {
            thresholds: fdt_report::Thresholds {
                fp_error: self.max_fp_error,
                fp_surface: self.max_fp_surface,
                surface_departure: self.max_departure,
                mirror_error: self.max_mirror_error,
                flips: self.max_flips,
                outside_vertices: self.max_outside,
                leaked_vertices: self.max_leaked,
            },
            ..Gate::default()
        };
        for x in [
            self.max_fp_error,
            self.max_fp_surface,
            self.max_departure,
            self.max_mirror_error,
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(format!("a threshold must be a fraction ≥ 0, not {x}"));
            }
        }
        for (names, level) in [
            (&self.allow, Severity::Note),
            (&self.warn, Severity::Warning),
            (&self.deny, Severity::Error),
        ] {
            for n in names {
                g.set_level(n, level).map_err(|e| e.to_string())?;
            }
        }
        Ok(g)
    }
}

/// Arguments of `fdt-build report`.
#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// The face model.
    pub model: PathBuf,
    /// The semantics file.
    pub semantics: PathBuf,
    /// Output file (`-`: standard output).
    #[arg(short, long)]
    pub output: PathBuf,
    /// html or json (default: from the output's extension; json for `-`).
    #[arg(long)]
    pub format: Option<String>,
    /// Worker threads for modelling and measuring (default: all cores).
    #[arg(short = 'j', long)]
    pub threads: Option<usize>,
    /// Print nothing but errors and failed checks.
    #[arg(short, long)]
    pub quiet: bool,
    /// Also play this FAP stream (.fap) on the tables: the skin triangles it turns over and
    /// which FAPs its folding frames need (repeatable; check `stream-flips`).
    #[arg(long, value_name = "FAP")]
    pub fap: Vec<PathBuf>,
    #[command(flatten)]
    pub gate: GateArgs,
}

/// Reads the streams a report plays, in order, each registered as an input of the session
/// (for depfiles); the first that does not read or parse is the failure.
pub fn load_streams(session: &mut Session, paths: &[PathBuf]) -> Result<Vec<Stream>, Failure> {
    let mut out = Vec::with_capacity(paths.len());
    for path in paths {
        let s = crate::play::load_stream(session, path)?;
        session.inputs.push(path.clone());
        let name = path.file_name().map_or_else(
            || path.display().to_string(),
            |f| f.to_string_lossy().into_owned(),
        );
        out.push((name, s.header.fps, s.fap_values()));
    }
    Ok(out)
}

/// Arguments of `fdt-build explain`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("what").required(true).args(["vertex", "fp"])))]
pub struct ExplainArgs {
    /// The face model.
    pub model: PathBuf,
    /// The semantics file.
    pub semantics: PathBuf,
    /// The vertex: OBJECT:N (a mesh, object or role name and a vertex index).
    #[arg(long, value_name = "OBJECT:N")]
    pub vertex: Option<String>,
    /// A feature point (`8.3`): its vertex, or the skin vertex nearest to it.
    #[arg(long, value_name = "FP")]
    pub fp: Option<String>,
    /// text or json.
    #[arg(long, default_value = "text")]
    pub format: String,
    /// Worker threads for modelling (default: all cores).
    #[arg(short = 'j', long)]
    pub threads: Option<usize>,
}

/// A report format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReportFormat {
    /// The self-contained page.
    Html,
    /// The versioned JSON document.
    Json,
}

/// The format of a report path: `.json` is JSON, anything else HTML.
pub fn format_of(path: &Path, given: Option<&str>) -> Result<ReportFormat, String> {
    match given {
        Some("html") => Ok(ReportFormat::Html),
        Some("json") => Ok(ReportFormat::Json),
        Some(other) => Err(format!("unknown report format `{other}`; use html or json")),
        None if path.as_os_str() == "-" => Ok(ReportFormat::Json),
        None => Ok(match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("json") => ReportFormat::Json,
            _ => ReportFormat::Html,
        }),
    }
}

/// Measures, renders and writes a report; prints the failed checks; returns whether the gate
/// fails (exit 1).
pub fn write_report(
    model: &FaceModel,
    compiled: &Compiled,
    gate: &Gate,
    streams: &[Stream],
    path: &Path,
    format: ReportFormat,
    quiet: bool,
) -> Result<bool, Failure> {
    let mut report = fdt_report::collect(model, compiled, gate);
    if !streams.is_empty() {
        report.streams = fdt_report::streams::measure(model, compiled, streams);
        fdt_report::regrade(&mut report, gate);
    }
    let bytes = match format {
        ReportFormat::Json => fdt_report::to_json(&report).into_bytes(),
        ReportFormat::Html => {
            let pics = fdt_report::pictures::draw(model, compiled, &Default::default());
            fdt_report::html::render(&report, &pics).into_bytes()
        }
    };
    if path.as_os_str() == "-" {
        let mut out = std::io::stdout().lock();
        out.write_all(&bytes)
            .and_then(|()| out.flush())
            .map_err(|e| Failure::Io(format!("cannot write to standard output: {e}")))?;
    } else {
        fdt_build::write_atomic(path, &bytes)
            .map_err(|e| Failure::Io(format!("cannot write {}: {e}", path.display())))?;
    }
    let failed = gate.fails(&report);
    let mut err = std::io::stderr().lock();
    for f in &report.findings {
        let shown = match f.severity {
            Severity::Error => true,
            Severity::Warning => !quiet || gate.deny_warnings,
            Severity::Note => false,
        };
        if shown {
            let level = if f.severity == Severity::Warning && gate.deny_warnings {
                "error"
            } else {
                f.severity.name()
            };
            let _ = writeln!(err, "{level}[report::{}]: {}", f.check, f.message);
        }
    }
    if !quiet {
        let s = &report.summary;
        let _ = writeln!(
            err,
            "{}report {}: {} of {} FAPs and {} of {} visemes/expressions implemented; {} errors, {} warnings, {} notes",
            if failed { "error: " } else { "" },
            if path.as_os_str() == "-" {
                "to standard output".to_string()
            } else {
                format!("written to {}", path.display())
            },
            s.implemented,
            s.low_level,
            s.high_level_implemented,
            s.high_level,
            s.errors,
            s.warnings,
            s.notes
        );
    } else if failed {
        let _ = writeln!(err, "error: the report fails its checks");
    }
    Ok(failed)
}

fn print_diagnostics(session: &Session, quiet: bool) {
    for d in session.diagnostics.iter() {
        if !quiet || d.is_error() {
            eprint!("{}", session.sources.render(d));
        }
    }
}

fn failure(session: &Session, f: &Failure) -> i32 {
    print_diagnostics(session, false);
    match f {
        Failure::Io(m) | Failure::Output(m) => eprintln!("error: {m}"),
        Failure::Invalid => {
            let n = session.diagnostics.error_count();
            eprintln!(
                "error: the input has {n} error{}; no report written",
                if n == 1 { "" } else { "s" }
            );
        }
    }
    f.exit_code()
}

/// Runs `report`; returns the exit code (0 pass, 1 a check fails or bad input, 2 usage/I/O).
pub fn run(a: &ReportArgs) -> i32 {
    let gate = match a.gate.gate() {
        Ok(g) => g,
        Err(e) => {
            eprintln!("error: {e}");
            return 2;
        }
    };
    let format = match format_of(&a.output, a.format.as_deref()) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return 2;
        }
    };
    let mut session = Session::new();
    let model = match fdt_build::load_model(&mut session, &a.model, &a.semantics) {
        Ok(m) => m,
        Err(f) => return failure(&session, &f),
    };
    let streams = match load_streams(&mut session, &a.fap) {
        Ok(s) => s,
        Err(f) => return failure(&session, &f),
    };
    print_diagnostics(&session, a.quiet);
    let opts = fdt_build::CompileOptions {
        threads: a.threads,
        ..fdt_build::CompileOptions::default()
    };
    // The report's measurements run in parallel too, on the same pool as the compile.
    let result = fdt_model::in_pool(a.threads, || -> Result<bool, Failure> {
        let compiled = fdt_build::compile(&model, &opts);
        write_report(
            &model, &compiled, &gate, &streams, &a.output, format, a.quiet,
        )
    });
    match result {
        Ok(false) => 0,
        Ok(true) => 1,
        Err(f) => failure(&session, &f),
    }
}

/// Runs `explain`; returns the exit code.
pub fn explain(a: &ExplainArgs) -> i32 {
    let json = match a.format.as_str() {
        "text" => false,
        "json" => true,
        other => {
            eprintln!("error: unknown --format `{other}`; use text or json");
            return 2;
        }
    };
    let query = match (&a.vertex, &a.fp) {
        (Some(v), _) => v.parse::<fdt_report::explain::Query>(),
        (None, Some(fp)) => fp
            .parse::<fdt_semantics::FpId>()
            .map(fdt_report::explain::Query::Fp)
            .map_err(|e| format!("`{fp}` is not a feature point label (like 8.3): {e}")),
        (None, None) => Err("give --vertex OBJECT:N or --fp FP".to_string()),
    };
    let query = match query {
        Ok(q) => q,
        Err(e) => {
            eprintln!("error: {e}");
            return 2;
        }
    };
    let mut session = Session::new();
    let model = match fdt_build::load_model(&mut session, &a.model, &a.semantics) {
        Ok(m) => m,
        Err(f) => return failure(&session, &f),
    };
    let opts = fdt_build::CompileOptions {
        threads: a.threads,
        ..fdt_build::CompileOptions::default()
    };
    let compiled = fdt_build::compile(&model, &opts);
    match fdt_report::explain::explain(&model, &compiled, &query) {
        Ok(e) => {
            if json {
                println!("{}", serde_json::to_string_pretty(&e).unwrap_or_default());
            } else {
                print!("{}", fdt_report::explain::to_text(&e));
            }
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}
