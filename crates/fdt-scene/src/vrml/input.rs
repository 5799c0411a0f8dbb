//! Reading VRML input files: gzip detection, UTF-8 checking, and `Inline` resolution.

use super::ast::Document;
use crate::LoadError;
use fdt_diag::{Diagnostic, Diagnostics, FileId, SourceMap, Span};
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};

/// How deep Inlines may include Inlines.
const MAX_INLINE_DEPTH: usize = 32;

/// Upper bound on a decompressed file (a gzip bomb guard): far above any face model, far below
/// the memory of a small machine.
const MAX_DECODED: u64 = 1 << 28;

/// True for the gzip magic bytes `1f 8b`.
pub fn is_gzip(bytes: &[u8]) -> bool {
    bytes.starts_with(&[0x1f, 0x8b])
}

/// Decodes file bytes into text: gunzips when the bytes start with the gzip magic, and checks
/// UTF-8. Returns the text and, when the bytes were not valid UTF-8, the offset of the first
/// bad byte (the text then has U+FFFD in its place). `Err` carries a message when the gzip
/// stream is corrupt.
pub fn decode(bytes: &[u8]) -> Result<(String, Option<usize>), String> {
    let owned;
    let raw: &[u8] = if is_gzip(bytes) {
        let mut out = Vec::new();
        flate2::read::MultiGzDecoder::new(bytes)
            .take(MAX_DECODED + 1)
            .read_to_end(&mut out)
            .map_err(|e| format!("not a valid gzip file: {e}"))?;
        if out.len() as u64 > MAX_DECODED {
            return Err(format!(
                "it decompresses to more than {} MiB, the most fdt-build reads (a gzip bomb?)",
                MAX_DECODED >> 20
            ));
        }
        owned = out;
        &owned
    } else {
        bytes
    };
    match std::str::from_utf8(raw) {
        Ok(s) => Ok((s.to_string(), None)),
        Err(e) => Ok((
            String::from_utf8_lossy(raw).into_owned(),
            Some(e.valid_up_to()),
        )),
    }
}

/// A file read, decoded and added to the source map.
pub(super) struct Opened {
    pub(super) file: FileId,
    pub(super) text: String,
    pub(super) canonical: PathBuf,
}

/// A parsed Inline'd file.
pub(super) struct Loaded {
    pub(super) doc: Document,
    pub(super) text: String,
}

/// State shared while one input and its Inlines are read.
pub(super) struct Loader<'s> {
    pub(super) sources: &'s mut SourceMap,
    /// Canonical paths of the files being converted, outermost first (cycle guard).
    stack: Vec<PathBuf>,
    /// The path each file id was read from (for resolving relative URLs).
    paths: BTreeMap<FileId, PathBuf>,
    pub(super) files_read: Vec<PathBuf>,
    /// The first file that could not be read; the whole load then fails with it.
    pub(super) io_error: Option<LoadError>,
}

impl<'s> Loader<'s> {
    pub(super) fn new(sources: &'s mut SourceMap) -> Loader<'s> {
        Loader {
            sources,
            stack: Vec::new(),
            paths: BTreeMap::new(),
            files_read: Vec::new(),
            io_error: None,
        }
    }

    /// Reads and decodes `path`, adds it to the source map, and pushes it on the Inline stack.
    /// UTF-8 problems are reported into `diags`.
    pub(super) fn open(
        &mut self,
        path: &Path,
        diags: &mut Diagnostics,
    ) -> Result<Opened, LoadError> {
        let io = |message: String| LoadError::Io {
            path: path.to_path_buf(),
            message,
        };
        let bytes = std::fs::read(path).map_err(|e| io(e.to_string()))?;
        let (text, bad_utf8) = decode(&bytes).map_err(io)?;
        let file = self.sources.add(path.display().to_string(), text.clone());
        if let Some(at) = bad_utf8 {
            diags.push(
                Diagnostic::error("the file is not valid UTF-8")
                    .with_code("vrml::utf8")
                    .with_label(file, Span::new(at, at + 1), "invalid byte here")
                    .with_help("VRML97 files are UTF-8; re-save the file as UTF-8"),
            );
        }
        let canonical = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        self.paths.insert(file, path.to_path_buf());
        self.files_read.push(path.to_path_buf());
        self.stack.push(canonical.clone());
        Ok(Opened {
            file,
            text,
            canonical,
        })
    }

    /// Loads the first usable URL of an Inline written in file `from` at `span`.
    pub(super) fn load(
        &mut self,
        from: FileId,
        urls: &[String],
        span: Span,
        diags: &mut Diagnostics,
    ) -> Option<Loaded> {
        if self.io_error.is_some() {
            return None;
        }
        let base = self
            .paths
            .get(&from)
            .and_then(|p| p.parent())
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let mut remote = Vec::new();
        let mut local = None;
        for u in urls {
            let u = u.split('#').next().unwrap_or("");
            let u = u.strip_prefix("file://").unwrap_or(u);
            if u.is_empty() {
                continue;
            }
            if u.contains("://") || u.starts_with("urn:") {
                remote.push(u.to_string());
                continue;
            }
            local = Some(base.join(u));
            break;
        }
        let Some(path) = local else {
            let d = if urls.is_empty() {
                Diagnostic::warning("Inline without a url")
                    .with_code("vrml::inline-url")
                    .with_label(from, span, "no url")
            } else {
                Diagnostic::warning("Inline has only remote URLs; it is not loaded")
                    .with_code("vrml::inline-remote")
                    .with_label(from, span, "remote URL")
                    .with_note(format!("URLs: {}", remote.join(", ")))
                    .with_help("download the file and Inline it by a relative path")
            };
            diags.push(d);
            return None;
        };
        let canonical = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
        if self.stack.contains(&canonical) {
            diags.push(
                Diagnostic::error(format!(
                    "Inline cycle: `{}` includes itself",
                    path.display()
                ))
                .with_code("vrml::inline-cycle")
                .with_label(from, span, "this Inline leads back to a file being read")
                .with_help("remove the Inline that closes the loop"),
            );
            return None;
        }
        if self.stack.len() >= MAX_INLINE_DEPTH {
            diags.push(
                Diagnostic::error(format!(
                    "Inlines are nested more than {MAX_INLINE_DEPTH} deep"
                ))
                .with_code("vrml::too-deep")
                .with_label(from, span, "too deep"),
            );
            return None;
        }
        let opened = match self.open(&path, diags) {
            Ok(o) => o,
            Err(e) => {
                self.io_error = Some(e);
                return None;
            }
        };
        let (doc, d) = super::parse(&opened.text, opened.file);
        diags.extend(d);
        debug_assert_eq!(self.stack.last(), Some(&opened.canonical));
        Some(Loaded {
            doc,
            text: opened.text,
        })
    }

    /// Marks the most recently loaded file as fully converted.
    pub(super) fn done(&mut self, _loaded: &Loaded) {
        self.stack.pop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn decode_plain_gzip_and_bad_utf8() {
        assert_eq!(decode(b"#VRML").unwrap(), ("#VRML".to_string(), None));
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        enc.write_all(b"#VRML V2.0 utf8\n").unwrap();
        let gz = enc.finish().unwrap();
        assert!(is_gzip(&gz));
        assert_eq!(decode(&gz).unwrap().0, "#VRML V2.0 utf8\n");
        let (t, bad) = decode(b"ab\xffc").unwrap();
        assert_eq!(bad, Some(2));
        assert!(t.contains('\u{fffd}'));
        assert!(decode(&[0x1f, 0x8b, 0, 1, 2]).is_err());
    }
}
