//! The independent checkers our outputs must pass: the Khronos glTF validator and `tovrmlx3d`.
//!
//! Each runner applies the [`crate::tool`] rule first where it can (the glTF validator
//! has two requirements, node and its npm package); `tovrmlx3d` is run after the caller's own
//! [`require`](crate::tool::require), since a test usually checks several files with it.

use crate::tool::{self, NODE};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus};

/// The folder of the validator script `validate.mjs` and its `node_modules`.
pub fn gltf_validator_dir() -> PathBuf {
    crate::repo_root().join("tests/gltf-validate")
}

/// What `node tests/gltf-validate/validate.mjs FILE...` said.
///
/// The script prints, per file, `FILE: N error(s), M warning(s), K info(s)` followed by its
/// messages, or `FILE: cannot validate: …`; it exits non-zero when any file has an error.
#[derive(Debug, Clone)]
pub struct GltfReport {
    /// Whether the script exited with status 0.
    pub success: bool,
    /// Its stdout followed by its stderr.
    pub text: String,
}

impl GltfReport {
    /// The error count the report gives for `file` (as it was passed to the validator), or
    /// `None` when no summary line names it (not validated, or unreadable).
    pub fn errors_in(&self, file: &Path) -> Option<usize> {
        let prefix = format!("{}: ", file.display());
        self.text.lines().find_map(|line| {
            let rest = line.strip_prefix(&prefix)?;
            rest.strip_suffix(")")?; // the summary line ends in "info(s)"
            rest.split_once(" error(s)")?.0.parse().ok()
        })
    }

    /// Asserts that the validator succeeded and reported zero errors for every one of `files`
    /// (warnings are allowed). Prints the report to stderr, so `--nocapture` shows warnings.
    #[track_caller]
    pub fn assert_valid<P: AsRef<Path>>(&self, files: &[P]) {
        eprintln!("{}", self.text);
        assert!(
            self.success,
            "the glTF validator found errors:\n{}",
            self.text
        );
        for f in files {
            let f = f.as_ref();
            assert_eq!(
                self.errors_in(f),
                Some(0),
                "{}: the glTF validator's verdict:\n{}",
                f.display(),
                self.text
            );
        }
    }
}

/// Runs the Khronos glTF validator on `files` (`.glb` or `.gltf`).
///
/// Returns `None` when node or the npm package is missing: then it has printed
/// `SKIPPED: … not installed (needed for {purpose}; …)`, or panicked under `CI=true` (see [`tool::require`]).
///
/// ```no_run
/// # let glb = std::path::PathBuf::from("out.glb");
/// if let Some(report) = fdt_testkit::validators::gltf_validator(&[&glb], "glTF validation") {
///     report.assert_valid(&[&glb]);
/// }
/// ```
#[track_caller]
pub fn gltf_validator<P: AsRef<Path>>(files: &[P], purpose: &str) -> Option<GltfReport> {
    let dir = gltf_validator_dir();
    if !tool::require(&NODE, purpose) {
        return None;
    }
    let installed = dir.join("node_modules/gltf-validator").is_dir();
    let why = tool::missing(
        "the npm package gltf-validator",
        purpose,
        "run `npm install` in tests/gltf-validate",
    );
    if !tool::require_that(installed, &why) {
        return None;
    }
    let out = Command::new(NODE.program)
        .arg(dir.join("validate.mjs"))
        .args(files.iter().map(AsRef::as_ref))
        .output()
        .expect("node runs (it answered --version)");
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    Some(GltfReport {
        success: out.status.success(),
        text,
    })
}

/// One run of `tovrmlx3d FILE --encoding=classic`.
#[derive(Debug, Clone)]
pub struct VrmlRun {
    /// Its exit status (0 even when it reports errors).
    pub status: ExitStatus,
    /// The file it wrote back, in classic VRML encoding.
    pub stdout: Vec<u8>,
    /// Its warnings and errors: the verdict.
    pub stderr: String,
}

impl VrmlRun {
    /// Asserts a clean read: exit status 0 and not a byte on stderr. `what` names the input
    /// in the failure message.
    #[track_caller]
    pub fn assert_silent(&self, what: &str) {
        assert!(
            self.status.success() && self.stderr.is_empty(),
            "tovrmlx3d on {what}: status {:?}, stderr:\n{}",
            self.status,
            self.stderr
        );
    }

    /// The rewritten file as text (lossy: tovrmlx3d writes UTF-8).
    pub fn stdout_text(&self) -> String {
        String::from_utf8_lossy(&self.stdout).into_owned()
    }
}

/// Runs `tovrmlx3d path --encoding=classic`. Call
/// [`tool::require(&TOVRMLX3D, …)`](crate::tool::require) first: this panics when the program
/// cannot be started.
#[track_caller]
pub fn tovrmlx3d(path: &Path) -> VrmlRun {
    let out = Command::new(tool::TOVRMLX3D.program)
        .arg(path)
        .arg("--encoding=classic")
        .output()
        .expect("run tovrmlx3d");
    VrmlRun {
        status: out.status,
        stdout: out.stdout,
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(success: bool, text: &str) -> GltfReport {
        GltfReport {
            success,
            text: text.into(),
        }
    }

    #[test]
    fn error_counts_are_read_per_file() {
        let r = report(
            false,
            "/t/a.glb: 0 error(s), 2 warning(s), 1 info(s)\n  warning X /p: m\n\
             /t/b.glb: 3 error(s), 0 warning(s), 0 info(s)\n/t/c.glb: cannot validate: nope\n",
        );
        assert_eq!(r.errors_in(Path::new("/t/a.glb")), Some(0));
        assert_eq!(r.errors_in(Path::new("/t/b.glb")), Some(3));
        assert_eq!(r.errors_in(Path::new("/t/c.glb")), None);
        assert_eq!(r.errors_in(Path::new("/t/d.glb")), None);
        // A file whose name ends another's is not confused with it.
        assert_eq!(r.errors_in(Path::new("a.glb")), None);
    }

    #[test]
    fn a_clean_report_is_valid() {
        let r = report(true, "x.glb: 0 error(s), 0 warning(s), 0 info(s)\n");
        r.assert_valid(&[Path::new("x.glb")]);
    }

    #[test]
    #[should_panic(expected = "verdict")]
    fn a_file_missing_from_the_report_is_not_valid() {
        let r = report(true, "x.glb: 0 error(s), 0 warning(s), 0 info(s)\n");
        r.assert_valid(&[Path::new("x.glb"), Path::new("y.glb")]);
    }

    #[test]
    #[should_panic(expected = "found errors")]
    fn a_failed_run_is_not_valid() {
        let r = report(false, "x.glb: 1 error(s), 0 warning(s), 0 info(s)\n");
        r.assert_valid(&[Path::new("x.glb")]);
    }
}
