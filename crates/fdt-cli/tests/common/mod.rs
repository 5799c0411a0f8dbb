//! What the binary's test files share: running `fdt-build`.

use assert_cmd::Command;
use std::ffi::OsStr;
use std::path::Path;

/// The `fdt-build` binary of this build.
pub fn bin() -> Command {
    Command::cargo_bin("fdt-build").expect("the binary is built")
}

/// Runs a build of `model` with `sem` to `out`, with `extra` arguments.
pub fn build(
    model: &Path,
    sem: &Path,
    out: &Path,
    extra: &[impl AsRef<OsStr>],
) -> std::process::Output {
    bin()
        .arg(model)
        .arg(sem)
        .arg("-o")
        .arg(out)
        .args(extra)
        .output()
        .expect("runs")
}
