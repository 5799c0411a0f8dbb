//! Machine-readable messages: `--message-format json`, one JSON object per line.
//!
//! Like cargo's, every line is an object whose `reason` names its kind. The schema (version 1,
//! documented in `docs/build-integration.md`):
//!
//! * `{"reason":"diagnostic","model":NAME,"severity":"error"|"warning"|"note","code":…,
//!   "message":…,"location":{"file":…,"line":L,"column":C}|null,"help":…|null,"notes":[…],
//!   "rendered":…}`: one problem a stage reported, with its location (1-based line and column).
//! * `{"reason":"model-finished","model":NAME,"status":"built"|"fresh"|"failed"|"skipped",
//!   "outputs":[…],"inputs":[…],"error":…|null,"duration_ms":N}`: the result of one model.
//!   `fresh` means up to date and not rebuilt, `skipped` not attempted after a `--fail-fast` stop.
//! * `{"reason":"batch-finished","success":bool,"built":N,"fresh":N,"failed":N,"skipped":N}`:
//!   always the last line.

use fdt_diag::{Diagnostic, SourceMap};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// A location in a source file, 1-based.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Location {
    /// The file's name as the build read it.
    pub file: String,
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1.
    pub column: usize,
}

/// One diagnostic, detached from the source map that rendered it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct DiagnosticMessage {
    /// `error`, `warning` or `note`.
    pub severity: String,
    /// The diagnostic's code, if any.
    pub code: Option<String>,
    /// What is wrong.
    pub message: String,
    /// Where (the primary label), if known.
    pub location: Option<Location>,
    /// How to fix it.
    pub help: Option<String>,
    /// Further notes.
    pub notes: Vec<String>,
    /// The human rendering (file:line:col, source line, caret).
    pub rendered: String,
}

impl DiagnosticMessage {
    /// Detaches `d`, resolving its location in `sources`.
    pub fn new(d: &Diagnostic, sources: &SourceMap) -> DiagnosticMessage {
        let severity = serde_json::to_value(d.severity)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_else(|| "error".to_string());
        let location = d.labels.first().map(|l| {
            let (line, column) = sources.line_col(l.file, l.span.start);
            Location {
                file: sources.name(l.file).to_string(),
                line,
                column,
            }
        });
        DiagnosticMessage {
            severity,
            code: d.code.clone(),
            message: d.message.clone(),
            location,
            help: d.help.clone(),
            notes: d.notes.clone(),
            rendered: sources.render(d),
        }
    }

    /// True for errors.
    pub fn is_error(&self) -> bool {
        self.severity == "error"
    }
}

/// What became of one model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Built and written.
    Built,
    /// Up to date; not rebuilt.
    Fresh,
    /// Failed; see the diagnostics and `error`.
    Failed,
    /// Not attempted (the batch stopped after a failure under `--fail-fast`).
    Skipped,
}

/// One line of `--message-format json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "kebab-case")]
pub enum Message {
    /// A diagnostic of one model (or of the manifest, with `model` empty).
    Diagnostic {
        /// The model's name.
        model: String,
        /// The diagnostic.
        #[serde(flatten)]
        diagnostic: DiagnosticMessage,
    },
    /// One model is done.
    ModelFinished {
        /// The model's name.
        model: String,
        /// What became of it.
        status: Status,
        /// Its output files.
        outputs: Vec<PathBuf>,
        /// Every file its build read (empty when it failed before reading).
        inputs: Vec<PathBuf>,
        /// Why it failed, in one line.
        error: Option<String>,
        /// Wall time in milliseconds.
        duration_ms: u64,
    },
    /// The batch is done (always the last line).
    BatchFinished {
        /// No model failed.
        success: bool,
        /// Models built.
        built: usize,
        /// Models up to date.
        fresh: usize,
        /// Models failed.
        failed: usize,
        /// Models not attempted.
        skipped: usize,
    },
}

impl Message {
    /// The message as one line of JSON (no trailing newline).
    pub fn to_line(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_carry_a_reason_and_round_trip() {
        let m = Message::BatchFinished {
            success: false,
            built: 1,
            fresh: 2,
            failed: 1,
            skipped: 0,
        };
        let line = m.to_line();
        assert!(line.starts_with("{\"reason\":\"batch-finished\""), "{line}");
        assert_eq!(serde_json::from_str::<Message>(&line).unwrap(), m);
    }

    #[test]
    fn diagnostic_has_location() {
        let mut sources = SourceMap::new();
        let f = sources.add("s.toml", "a = 1\nb = 2\n");
        let d = Diagnostic::error("bad b").with_label(f, fdt_diag::Span::new(6, 7), "here");
        let m = DiagnosticMessage::new(&d, &sources);
        assert_eq!(
            m.location,
            Some(Location {
                file: "s.toml".into(),
                line: 2,
                column: 1
            })
        );
        assert!(m.is_error());
        let line = Message::Diagnostic {
            model: "x".into(),
            diagnostic: m,
        }
        .to_line();
        let v: serde_json::Value = serde_json::from_str(&line).unwrap();
        assert_eq!(v["reason"], "diagnostic");
        assert_eq!(v["severity"], "error");
        assert_eq!(v["location"]["line"], 2);
    }
}
