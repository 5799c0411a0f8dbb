//! Atomic output files: a file is written whole or not at all.
//!
//! The bytes go to a new temporary file in the destination's own folder (so the rename stays on
//! one file system), are synced, and the file is renamed over the destination. On any error the
//! temporary file is removed and the destination keeps its previous contents.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` atomically.
///
/// ```
/// let dir = std::env::temp_dir().join(format!("fdt-headgen-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let path = dir.join("picture.png");
/// fdt_headgen::atomic::write_atomic(&path, b"bytes").unwrap();
/// assert_eq!(std::fs::read(&path).unwrap(), b"bytes");
/// assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "no temporary file is left");
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let (tmp, mut file) = create_temporary(path)?;
    let written = file
        .write_all(bytes)
        .and_then(|()| file.sync_all())
        .and_then(|()| {
            drop(file);
            std::fs::rename(&tmp, path)
        });
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// Creates a file that did not exist, next to `path`: `.NAME.PID-N.tmp`.
fn create_temporary(path: &Path) -> std::io::Result<(PathBuf, std::fs::File)> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    let mut n = 0u32;
    loop {
        let tmp = dir.join(format!(".{name}.{}-{n}.tmp", std::process::id()));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => return Ok((tmp, f)),
            // Left by another run or writer of the same process: take the next name.
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && n < 1000 => n += 1,
            Err(e) => return Err(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_old_file_whole() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.png");
        std::fs::write(&p, b"old").unwrap();
        write_atomic(&p, b"new contents").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new contents");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_temporary_name_in_use_is_skipped() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.png");
        let taken = dir
            .path()
            .join(format!(".a.png.{}-0.tmp", std::process::id()));
        std::fs::write(&taken, b"someone else's").unwrap();
        write_atomic(&p, b"mine").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"mine");
        assert_eq!(std::fs::read(&taken).unwrap(), b"someone else's");
    }

    #[test]
    fn failure_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("no-such-folder").join("a.png");
        assert!(write_atomic(&p, b"x").is_err());
        assert!(!p.exists());
        // A destination that is a folder: the rename fails, the temporary file is removed.
        let folder = dir.path().join("folder");
        std::fs::create_dir(&folder).unwrap();
        std::fs::write(folder.join("inside"), b"").unwrap();
        assert!(write_atomic(&folder, b"x").is_err());
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, vec![std::ffi::OsString::from("folder")], "{left:?}");
    }
}
