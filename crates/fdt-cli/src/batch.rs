//! Batch builds: many models, in parallel, skipping those whose outputs are up to date.
//!
//! [`run`] takes a [`Batch`] (from a manifest or from `MODEL SEMANTICS` pairs) and builds every
//! model on a pool of `jobs` threads; the modelers of one model share the same pool, so the
//! whole batch never uses more than `jobs` threads. One model's failure is recorded in its
//! [`ModelReport`] and does not stop the others, unless [`RunOptions::fail_fast`] is set: then
//! models not started yet are [`Status::Skipped`].
//!
//! Before building a model, [`build_model`] asks the [cache] whether each output
//! is still fresh; if all are, the model is [`Status::Fresh`] and nothing is read but the
//! recorded inputs. Otherwise the model is loaded, compiled and every output written with its
//! build key (in the `.fdt` header and the sidecar record).
//!
//! Results come back in batch order whatever the thread count; `on_event` sees them as they
//! finish (from worker threads), for progress bars and streamed messages.
//!
//! ```no_run
//! use fdt_build::batch::{run, RunOptions};
//! use fdt_build::manifest::load_manifest;
//! use std::path::Path;
//! let mut sources = fdt_diag::SourceMap::new();
//! let batch = load_manifest(Path::new("models.toml"), &mut sources).expect("a valid manifest");
//! let report = run(&batch, &RunOptions { jobs: 2, ..RunOptions::default() }, &|_event| {});
//! assert!(report.success());
//! ```

use crate::cache;
use crate::manifest::{Batch, ModelSpec};
use crate::messages::{DiagnosticMessage, Status};
use crate::{Failure, Session};
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How a batch runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunOptions {
    /// Threads (models built at once, and modelers within them). At least 1.
    pub jobs: usize,
    /// Rebuild even when the outputs are up to date.
    pub force: bool,
    /// Stop starting models after the first failure.
    pub fail_fast: bool,
}

impl Default for RunOptions {
    fn default() -> RunOptions {
        RunOptions {
            jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
            force: false,
            fail_fast: false,
        }
    }
}

/// What became of one model.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelReport {
    /// The model's name in the batch.
    pub name: String,
    /// Built, fresh, failed or skipped.
    pub status: Status,
    /// Its outputs (written, or up to date).
    pub outputs: Vec<PathBuf>,
    /// Every file the build read (for a fresh model: as recorded by the last build).
    pub inputs: Vec<PathBuf>,
    /// Everything the stages reported, warnings included.
    pub diagnostics: Vec<DiagnosticMessage>,
    /// Why it failed, in one line.
    pub error: Option<String>,
    /// Wall time.
    pub duration: Duration,
    /// Exit code of a failure (1 invalid input, 2 I/O); 0 otherwise.
    pub exit_code: i32,
}

/// A progress event, delivered from the thread that built the model.
#[derive(Debug)]
pub enum Event<'a> {
    /// A model starts (it may still turn out fresh).
    Started {
        /// Its index in the batch.
        index: usize,
        /// Its name.
        name: &'a str,
    },
    /// A model is done.
    Finished {
        /// Its index in the batch.
        index: usize,
        /// The result.
        report: &'a ModelReport,
    },
}

/// The results of a batch, in batch order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BatchReport {
    /// One report per model.
    pub models: Vec<ModelReport>,
}

impl BatchReport {
    /// Number of models with `status`.
    pub fn count(&self, status: Status) -> usize {
        self.models.iter().filter(|m| m.status == status).count()
    }

    /// True when no model failed or was skipped.
    pub fn success(&self) -> bool {
        self.count(Status::Failed) == 0 && self.count(Status::Skipped) == 0
    }

    /// The process exit code: 0 when all succeeded, else the worst failure's (2 beats 1).
    pub fn exit_code(&self) -> i32 {
        let worst = self.models.iter().map(|m| m.exit_code).max().unwrap_or(0);
        if worst == 0 && !self.success() {
            1
        } else {
            worst
        }
    }

    /// Every input of every model, once each, in batch order.
    pub fn inputs(&self) -> Vec<PathBuf> {
        let mut all: Vec<PathBuf> = Vec::new();
        for p in self.models.iter().flat_map(|m| m.inputs.iter()) {
            if !all.contains(p) {
                all.push(p.clone());
            }
        }
        all
    }
}

/// Builds every model of `batch`.
pub fn run(batch: &Batch, opts: &RunOptions, on_event: &(dyn Fn(Event<'_>) + Sync)) -> BatchReport {
    let stop = AtomicBool::new(false);
    let one = |(index, spec): (usize, &ModelSpec)| {
        let report = if opts.fail_fast && stop.load(Ordering::SeqCst) {
            skipped(spec)
        } else {
            on_event(Event::Started {
                index,
                name: &spec.name,
            });
            build_model(spec, opts.force)
        };
        if report.status == Status::Failed {
            stop.store(true, Ordering::SeqCst);
        }
        on_event(Event::Finished {
            index,
            report: &report,
        });
        report
    };
    // With one thread rayon runs the items in order, so `-j 1` is a plain sequential build.
    let models = fdt_model::in_pool(Some(opts.jobs), || {
        batch.models.par_iter().enumerate().map(one).collect()
    });
    BatchReport { models }
}

fn skipped(spec: &ModelSpec) -> ModelReport {
    ModelReport {
        name: spec.name.clone(),
        status: Status::Skipped,
        outputs: spec.outputs.iter().map(|o| o.path.clone()).collect(),
        inputs: Vec::new(),
        diagnostics: Vec::new(),
        error: Some("not built: an earlier model failed (--fail-fast)".to_string()),
        duration: Duration::ZERO,
        exit_code: 0,
    }
}

/// Builds one model unless all its outputs are fresh (or `force`).
pub fn build_model(spec: &ModelSpec, force: bool) -> ModelReport {
    let start = Instant::now();
    let mut report = ModelReport {
        name: spec.name.clone(),
        status: Status::Built,
        outputs: spec.outputs.iter().map(|o| o.path.clone()).collect(),
        inputs: Vec::new(),
        diagnostics: Vec::new(),
        error: None,
        duration: Duration::ZERO,
        exit_code: 0,
    };
    if !force && let Some(inputs) = all_fresh(spec) {
        report.status = Status::Fresh;
        report.inputs = inputs;
        report.duration = start.elapsed();
        return report;
    }
    let mut session = Session::new();
    let result = build_into(spec, &mut session);
    report.diagnostics = session
        .diagnostics
        .iter()
        .map(|d| DiagnosticMessage::new(d, &session.sources))
        .collect();
    report.inputs = dedup(session.inputs);
    if let Err(f) = result {
        report.status = Status::Failed;
        report.exit_code = f.exit_code();
        report.error = Some(match f {
            Failure::Io(m) | Failure::Output(m) => m,
            Failure::Invalid => {
                let n = session.diagnostics.error_count();
                format!(
                    "the input has {n} error{}; no output written",
                    if n == 1 { "" } else { "s" }
                )
            }
        });
    }
    report.duration = start.elapsed();
    report
}

fn dedup(paths: Vec<PathBuf>) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = Vec::new();
    for p in paths {
        if !out.contains(&p) {
            out.push(p);
        }
    }
    out
}

/// The recorded inputs when every output of `spec` is fresh.
fn all_fresh(spec: &ModelSpec) -> Option<Vec<PathBuf>> {
    let required = [spec.mesh.as_path(), spec.semantics.as_path()];
    let mut inputs = None;
    for o in &spec.outputs {
        let i = cache::is_fresh(o, &spec.options, &required)?;
        inputs.get_or_insert(i);
    }
    inputs.map(|i| i.into_iter().map(|h| h.path).collect())
}

fn build_into(spec: &ModelSpec, session: &mut Session) -> Result<(), Failure> {
    let model = crate::load_model(session, &spec.mesh, &spec.semantics)?;
    let hashed = cache::hash_inputs(&session.inputs).map_err(Failure::Io)?;
    let opts = crate::CompileOptions {
        faps: spec.options.faps.clone(),
        high_level: spec.options.high_level,
        // The batch's pool is current: the modelers share its threads.
        threads: None,
        // A batch writes tables only: no report reads why each vertex moves.
        provenance: false,
    };
    let compiled = crate::compile(&model, &opts);
    for o in &spec.outputs {
        let key = cache::build_key(&hashed, &spec.options, o.format);
        let io = |e: std::io::Error| Failure::Io(format!("cannot write {}: {e}", o.path.display()));
        if let Some(dir) = o.path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        // Drop the old record first: if writing the output fails half-way, no record vouches
        // for whatever is left.
        let sidecar = cache::sidecar_path(&o.path);
        if sidecar.exists() {
            std::fs::remove_file(&sidecar).map_err(io)?;
        }
        crate::write_output(&model, &compiled, o.format, &o.path, key)?;
        cache::write_record(&o.path, &key, &hashed).map_err(io)?;
    }
    Ok(())
}
