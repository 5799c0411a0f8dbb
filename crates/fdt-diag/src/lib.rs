//! Diagnostics for people, shared by every stage of fdt-build.
//!
//! Every front end (VRML97, OBJ, glTF, `semantics.toml`, `.fap` streams) reports problems as
//! [`Diagnostic`]s that point into a source file by byte [`Span`]. A [`SourceMap`] owns the text
//! of every file read during a build and renders diagnostics the way rustc does:
//!
//! ```text
//! error: unknown field `coordIndx` in IndexedFaceSet
//!   ┌─ head.wrl:12:5
//!    │
//! 12 │     coordIndx [ 0 1 2 -1 ]
//!    │     ^^^^^^^^^ unknown field
//!    │
//!    = help: did you mean `coordIndex`?
//! ```
//!
//! Libraries only *collect* diagnostics (into a [`Diagnostics`] list); the binary decides how to
//! print them and which exit code follows.
//!
//! Files are read as bytes and decoded with [`decode_utf8`]: a file in another encoding still
//! gets a diagnostic at its first bad byte ([`NotUtf8::diagnostic`]) with a hint for the
//! encoding it seems to have (UTF-16, Latin-1, or not text at all).
//!
//! ```
//! use fdt_diag::{Diagnostic, SourceMap, Span};
//! let mut map = SourceMap::new();
//! let file = map.add("a.wrl", "Shape { geomtry NULL }\n");
//! let d = Diagnostic::error("unknown field `geomtry` in Shape")
//!     .with_label(file, Span::new(8, 15), "unknown field")
//!     .with_help("did you mean `geometry`?");
//! let text = map.render(&d);
//! assert!(text.contains("a.wrl:1:9"));
//! assert_eq!(map.line_col(file, 8), (1, 9));
//! ```

mod text;

pub use text::{Encoding, NotUtf8, decode_utf8};

use codespan_reporting::diagnostic as cs;
use codespan_reporting::files::SimpleFiles;
use codespan_reporting::term;
use serde::Serialize;

/// A half-open byte range `start..end` in one source file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, PartialOrd, Ord)]
pub struct Span {
    /// First byte.
    pub start: u32,
    /// One past the last byte.
    pub end: u32,
}

impl Span {
    /// A span from byte offsets (saturated to `u32`).
    pub fn new(start: usize, end: usize) -> Span {
        let c = |v: usize| u32::try_from(v).unwrap_or(u32::MAX);
        Span {
            start: c(start),
            end: c(end.max(start)),
        }
    }

    /// The smallest span covering both.
    pub fn join(self, other: Span) -> Span {
        Span {
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }

    /// As a `usize` range, for slicing the source.
    pub fn range(self) -> std::ops::Range<usize> {
        self.start as usize..self.end as usize
    }
}

impl From<std::ops::Range<usize>> for Span {
    fn from(r: std::ops::Range<usize>) -> Span {
        Span::new(r.start, r.end)
    }
}

/// Identifies a file in a [`SourceMap`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, PartialOrd, Ord)]
pub struct FileId(pub usize);

/// How bad a diagnostic is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// The input is wrong; no output is written.
    Error,
    /// Suspicious but usable.
    Warning,
    /// Information attached to the build.
    Note,
}

/// A place in a source file with a short message.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Label {
    /// The file the span points into.
    pub file: FileId,
    /// Bytes the label underlines.
    pub span: Span,
    /// What is at that place.
    pub message: String,
}

/// One problem found in the input, with where it is and how to fix it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Diagnostic {
    /// Error, warning or note.
    pub severity: Severity,
    /// A stable machine-readable code such as `vrml::unknown-field`, if any.
    pub code: Option<String>,
    /// One line saying what is wrong.
    pub message: String,
    /// The primary label first, then secondary ones.
    pub labels: Vec<Label>,
    /// Extra context (`= note: …`).
    pub notes: Vec<String>,
    /// How to fix it (`= help: …`).
    pub help: Option<String>,
}

impl Diagnostic {
    fn new(severity: Severity, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity,
            code: None,
            message: message.into(),
            labels: Vec::new(),
            notes: Vec::new(),
            help: None,
        }
    }
    /// A new error.
    pub fn error(message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(Severity::Error, message)
    }
    /// A new warning.
    pub fn warning(message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(Severity::Warning, message)
    }
    /// A new note.
    pub fn note(message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(Severity::Note, message)
    }
    /// Sets the stable code.
    pub fn with_code(mut self, code: impl Into<String>) -> Diagnostic {
        self.code = Some(code.into());
        self
    }
    /// Adds a label; the first one added is the primary label.
    pub fn with_label(
        mut self,
        file: FileId,
        span: Span,
        message: impl Into<String>,
    ) -> Diagnostic {
        self.labels.push(Label {
            file,
            span,
            message: message.into(),
        });
        self
    }
    /// Adds a note line.
    pub fn with_note(mut self, note: impl Into<String>) -> Diagnostic {
        self.notes.push(note.into());
        self
    }
    /// Sets the hint that says how to fix the problem.
    pub fn with_help(mut self, help: impl Into<String>) -> Diagnostic {
        self.help = Some(help.into());
        self
    }
    /// True for errors.
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// An ordered list of diagnostics collected by a stage.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
#[serde(transparent)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl Diagnostics {
    /// An empty list.
    pub fn new() -> Diagnostics {
        Diagnostics(Vec::new())
    }
    /// Appends one.
    pub fn push(&mut self, d: Diagnostic) {
        self.0.push(d);
    }
    /// Appends all of another list.
    pub fn extend(&mut self, other: Diagnostics) {
        self.0.extend(other.0);
    }
    /// True when any is an error.
    pub fn has_errors(&self) -> bool {
        self.0.iter().any(Diagnostic::is_error)
    }
    /// Number of errors.
    pub fn error_count(&self) -> usize {
        self.0.iter().filter(|d| d.is_error()).count()
    }
    /// Number of warnings.
    pub fn warning_count(&self) -> usize {
        self.0
            .iter()
            .filter(|d| d.severity == Severity::Warning)
            .count()
    }
    /// Iterates in order.
    pub fn iter(&self) -> std::slice::Iter<'_, Diagnostic> {
        self.0.iter()
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
    /// Number of diagnostics.
    pub fn len(&self) -> usize {
        self.0.len()
    }
}

impl IntoIterator for Diagnostics {
    type Item = Diagnostic;
    type IntoIter = std::vec::IntoIter<Diagnostic>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.into_iter()
    }
}

/// The text of every file read during a build, for rendering diagnostics.
#[derive(Default)]
pub struct SourceMap {
    files: SimpleFiles<String, String>,
    names: Vec<String>,
}

impl std::fmt::Debug for SourceMap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SourceMap")
            .field("files", &self.names)
            .finish()
    }
}

impl SourceMap {
    /// An empty map.
    pub fn new() -> SourceMap {
        SourceMap::default()
    }

    /// Adds a file by its display name and text; returns its id.
    pub fn add(&mut self, name: impl Into<String>, text: impl Into<String>) -> FileId {
        let name = name.into();
        self.names.push(name.clone());
        FileId(self.files.add(name, text.into()))
    }

    /// The display name of a file.
    pub fn name(&self, file: FileId) -> &str {
        self.names.get(file.0).map_or("<unknown>", String::as_str)
    }

    /// The text of a file.
    pub fn text(&self, file: FileId) -> &str {
        self.files.get(file.0).map_or("", |f| f.source().as_str())
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, file: FileId, offset: u32) -> (usize, usize) {
        let text = self.text(file);
        let mut off = (offset as usize).min(text.len());
        while off > 0 && !text.is_char_boundary(off) {
            off -= 1;
        }
        let before = &text[..off];
        let line = before.bytes().filter(|&b| b == b'\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let col = text[line_start..off].chars().count() + 1;
        (line, col)
    }

    /// `file:line:col` of a label's start.
    pub fn location(&self, label: &Label) -> String {
        let (l, c) = self.line_col(label.file, label.span.start);
        format!("{}:{}:{}", self.name(label.file), l, c)
    }

    /// Renders one diagnostic rustc-style, without colour.
    pub fn render(&self, d: &Diagnostic) -> String {
        let config = term::Config::default();
        let cd = self.to_codespan(d);
        term::emit_into_string(&config, &self.files, &cd).unwrap_or_else(|_| {
            // A span past the end of its file: fall back to a plain line rather than lose the message.
            format!("{}: {}\n", severity_word(d.severity), d.message)
        })
    }

    /// Renders every diagnostic in order, separated as rustc does.
    pub fn render_all(&self, ds: &Diagnostics) -> String {
        ds.iter().map(|d| self.render(d)).collect()
    }

    fn to_codespan(&self, d: &Diagnostic) -> cs::Diagnostic<usize> {
        let sev = match d.severity {
            Severity::Error => cs::Severity::Error,
            Severity::Warning => cs::Severity::Warning,
            Severity::Note => cs::Severity::Note,
        };
        let mut labels = Vec::new();
        for (i, l) in d.labels.iter().enumerate() {
            let len = self.text(l.file).len();
            let start = (l.span.start as usize).min(len);
            let end = (l.span.end as usize).clamp(start, len);
            let lab = if i == 0 {
                cs::Label::primary(l.file.0, start..end)
            } else {
                cs::Label::secondary(l.file.0, start..end)
            };
            labels.push(lab.with_message(l.message.clone()));
        }
        let mut notes = d.notes.clone();
        if let Some(h) = &d.help {
            notes.push(format!("help: {h}"));
        }
        let mut out = cs::Diagnostic::new(sev)
            .with_message(d.message.clone())
            .with_labels(labels)
            .with_notes(notes);
        if let Some(c) = &d.code {
            out = out.with_code(c.clone());
        }
        out
    }
}

fn severity_word(s: Severity) -> &'static str {
    match s {
        Severity::Error => "error",
        Severity::Warning => "warning",
        Severity::Note => "note",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_characters() {
        let mut m = SourceMap::new();
        let f = m.add("x", "ab\nçd e\n");
        assert_eq!(m.line_col(f, 0), (1, 1));
        assert_eq!(m.line_col(f, 3), (2, 1));
        // 'ç' is two bytes; 'e' sits at byte 7, character column 4.
        assert_eq!(m.line_col(f, 7), (2, 4));
    }

    #[test]
    fn render_has_location_line_caret_and_help() {
        let mut m = SourceMap::new();
        let f = m.add("m.toml", "[x]\nskin = 3\n");
        let d = Diagnostic::error("expected a string")
            .with_label(f, Span::new(11, 12), "a number")
            .with_help("write the object name in quotes");
        let s = m.render(&d);
        assert!(s.contains("m.toml:2:8"), "{s}");
        assert!(s.contains("skin = 3"), "{s}");
        assert!(s.contains('^'), "{s}");
        assert!(s.contains("help: write the object name in quotes"), "{s}");
    }

    #[test]
    fn out_of_range_span_does_not_panic() {
        let mut m = SourceMap::new();
        let f = m.add("m", "abc");
        let d = Diagnostic::warning("w").with_label(f, Span::new(10, 20), "far");
        let _ = m.render(&d);
    }
}
