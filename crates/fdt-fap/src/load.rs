//! Reading a `.fap` file from disk: the bytes, the UTF-8 check, then [`crate::read`].

use fdt_diag::{Diagnostics, SourceMap, decode_utf8};
use std::path::{Path, PathBuf};

/// Why [`load`] failed.
#[derive(Debug)]
pub enum LoadError {
    /// The file could not be read (exit code 2).
    Io {
        /// The path as it was opened.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// The file is not a valid stream (exit code 1): every diagnostic, at least one an error. A
    /// file that is not UTF-8 is one of these, pointing at its first bad byte.
    Invalid(Diagnostics),
}

impl std::fmt::Display for LoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LoadError::Io { path, message } => {
                write!(f, "cannot read {}: {message}", path.display())
            }
            LoadError::Invalid(d) => write!(f, "the FAP stream has {} error(s)", d.error_count()),
        }
    }
}

impl std::error::Error for LoadError {}

impl LoadError {
    /// The process exit code for this error: 2 for I/O, 1 for invalid input.
    pub fn exit_code(&self) -> i32 {
        match self {
            LoadError::Io { .. } => 2,
            LoadError::Invalid(_) => 1,
        }
    }
}

/// Reads the `.fap` file at `path`, adds its text to `sources` (under the path as displayed) and
/// parses it with [`crate::read`]. On success the warnings are returned with the stream.
///
/// ```
/// use fdt_diag::SourceMap;
/// let path = std::env::temp_dir().join(format!("fdt-fap-doc-{}-latin1.fap", std::process::id()));
/// std::fs::write(&path, b"# caf\xe9\n2.1 x 25 0\n").unwrap();
/// let mut sources = SourceMap::new();
/// let result = fdt_fap::load(&path, &mut sources);
/// std::fs::remove_file(&path).unwrap();
/// match result {
///     Err(fdt_fap::LoadError::Invalid(d)) => {
///         let shown = sources.render_all(&d);
///         assert!(shown.contains("latin1.fap:1:6"), "{shown}");
///         assert!(shown.contains("save it as UTF-8"), "{shown}");
///     }
///     other => panic!("{other:?}"),
/// }
/// ```
pub fn load(
    path: &Path,
    sources: &mut SourceMap,
) -> Result<(crate::FapStream, Diagnostics), LoadError> {
    let bytes = std::fs::read(path).map_err(|e| LoadError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let (text, bad) = decode_utf8(&bytes);
    let file = sources.add(path.display().to_string(), text);
    if let Some(bad) = bad {
        let mut d = Diagnostics::new();
        d.push(bad.diagnostic(file, "fap::utf8", "the FAP stream", ".fap files"));
        return Err(LoadError::Invalid(d));
    }
    crate::read(sources.text(file), file).map_err(LoadError::Invalid)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MASK_3: &str = "0 0 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0";

    /// Writes `bytes` to a file of its own and loads it.
    fn load_bytes(
        tag: &str,
        bytes: &[u8],
    ) -> (
        Result<(crate::FapStream, Diagnostics), LoadError>,
        SourceMap,
    ) {
        let path =
            std::env::temp_dir().join(format!("fdt-fap-load-{}-{tag}.fap", std::process::id()));
        std::fs::write(&path, bytes).unwrap();
        let mut sources = SourceMap::new();
        let r = load(&path, &mut sources);
        std::fs::remove_file(&path).unwrap();
        (r, sources)
    }

    #[test]
    fn a_good_file_loads() {
        let text = format!("2.1 ok 25 1\n{MASK_3}\n0 120\n");
        let (r, _) = load_bytes("good", text.as_bytes());
        let (s, w) = r.unwrap();
        assert!(w.is_empty());
        assert_eq!(s.frames.len(), 1);
    }

    #[test]
    fn utf16_is_an_input_error_at_the_start() {
        let text = format!("2.1 ok 25 1\n{MASK_3}\n0 120\n");
        let mut bytes = vec![0xFF, 0xFE];
        bytes.extend(text.encode_utf16().flat_map(u16::to_le_bytes));
        let (r, sources) = load_bytes("utf16", &bytes);
        let Err(e @ LoadError::Invalid(_)) = r else {
            panic!("{r:?}")
        };
        assert_eq!(e.exit_code(), 1);
        let LoadError::Invalid(d) = e else {
            unreachable!()
        };
        let shown = sources.render_all(&d);
        assert!(shown.contains(":1:1"), "{shown}");
        assert!(shown.contains("UTF-16"), "{shown}");
    }

    #[test]
    fn a_missing_file_is_an_io_error() {
        let mut sources = SourceMap::new();
        let r = load(Path::new("/nonexistent/fdt-fap/x.fap"), &mut sources);
        let Err(e @ LoadError::Io { .. }) = r else {
            panic!("{r:?}")
        };
        assert_eq!(e.exit_code(), 2);
        assert!(
            e.to_string()
                .starts_with("cannot read /nonexistent/fdt-fap/x.fap")
        );
    }

    #[test]
    fn an_overflowing_value_says_so() {
        let text = format!("2.1 big 25 1\n{MASK_3}\n0 1e999\n");
        let (r, sources) = load_bytes("overflow", text.as_bytes());
        let Err(LoadError::Invalid(d)) = r else {
            panic!("{r:?}")
        };
        let shown = sources.render_all(&d);
        assert!(shown.contains("`1e999` is too large"), "{shown}");
        assert!(shown.contains(":3:3"), "{shown}");
    }
}
