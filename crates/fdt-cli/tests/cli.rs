//! Tests of the `fdt-build` binary: exit codes, atomic output, determinism, stdout, check/inspect.

mod common;
use common::{bin, build};

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn small_head() -> (PathBuf, PathBuf) {
    let r = root();
    (
        r.join("tests/heads/small-head.wrl"),
        r.join("tests/heads/small-head.toml"),
    )
}

#[test]
fn builds_every_format_of_the_small_head() {
    let (m, s) = small_head();
    let dir = tempfile::tempdir().unwrap();
    for ext in ["fdt", "wrl", "bt", "json"] {
        let out = dir.path().join(format!("head.{ext}"));
        let o = build(&m, &s, &out, &["-q"]);
        assert!(
            o.status.success(),
            "{ext}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(
            std::fs::metadata(&out).unwrap().len() > 100,
            "{ext} output is empty"
        );
    }
    // Nothing but the outputs is left in the folder (no temporary files).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 4);
}

#[test]
fn output_is_identical_for_any_thread_count() {
    let (m, s) = small_head();
    let dir = tempfile::tempdir().unwrap();
    for ext in ["fdt", "wrl"] {
        let a = dir.path().join(format!("a.{ext}"));
        let b = dir.path().join(format!("b.{ext}"));
        assert!(build(&m, &s, &a, &["-q", "-j", "1"]).status.success());
        assert!(build(&m, &s, &b, &["-q", "-j", "2"]).status.success());
        assert_eq!(
            std::fs::read(&a).unwrap(),
            std::fs::read(&b).unwrap(),
            "{ext} differs between -j 1 and -j 2"
        );
    }
}

#[test]
fn invalid_semantics_exit_1_with_location_and_no_output() {
    let (m, _) = small_head();
    let dir = tempfile::tempdir().unwrap();
    let sem = dir.path().join("bad.toml");
    std::fs::write(
        &sem,
        "[model]\nname = \"x\"\n[objects]\nskin = \"Skin\"\n[feature_points]\n\"2.1\" = { object = \"Skin\", vertx = 3 }\n",
    )
    .unwrap();
    let out = dir.path().join("out.fdt");
    let o = build(&m, &sem, &out, &[] as &[&str]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.toml:6:"), "no file:line:col in:\n{err}");
    assert!(err.contains("vertex"), "no suggestion in:\n{err}");
    assert!(!out.exists(), "a failed build left an output file");
}

#[test]
fn failed_build_keeps_the_previous_output() {
    let (m, _) = small_head();
    let dir = tempfile::tempdir().unwrap();
    let sem = dir.path().join("bad.toml");
    std::fs::write(&sem, "[model]\nname = 3\n").unwrap();
    let out = dir.path().join("out.fdt");
    std::fs::write(&out, b"previous").unwrap();
    let o = build(&m, &sem, &out, &[] as &[&str]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(std::fs::read(&out).unwrap(), b"previous");
}

#[test]
fn missing_input_is_exit_2() {
    let (_, s) = small_head();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.fdt");
    let o = build(&dir.path().join("nope.wrl"), &s, &out, &[] as &[&str]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope.wrl"));
    assert!(!out.exists());
}

#[test]
fn usage_errors_are_exit_2() {
    let (m, s) = small_head();
    // No -o.
    let o = bin().arg(&m).arg(&s).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    // An extension that names no format.
    let o = bin()
        .arg(&m)
        .arg(&s)
        .args(["-o", "out.txt"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--format"));
    // A binary format to stdout.
    let o = bin()
        .arg(&m)
        .arg(&s)
        .args(["-o", "-", "--format", "fdt"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn text_formats_go_to_stdout() {
    let (m, s) = small_head();
    let o = bin()
        .arg(&m)
        .arg(&s)
        .args(["-o", "-", "--format", "json", "-q"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("stdout is JSON");
    assert!(v.is_object());
}

#[test]
fn check_prints_summary_and_json() {
    let (m, s) = small_head();
    let o = bin().arg("check").arg(&m).arg(&s).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    for needle in ["objects:", "feature points:", "face frame", "FAPU", "FAPs:"] {
        assert!(text.contains(needle), "`{needle}` missing from:\n{text}");
    }
    let o = bin()
        .arg("check")
        .arg(&m)
        .arg(&s)
        .args(["--format", "json"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    assert_eq!(v["schema"], "fdt-build/check");
    assert_eq!(v["ok"], true);
}

#[test]
fn check_of_broken_semantics_reports_every_error_as_json() {
    let (m, _) = small_head();
    let dir = tempfile::tempdir().unwrap();
    let sem = dir.path().join("bad.toml");
    std::fs::write(
        &sem,
        "[model]\nname = \"x\"\n[objects]\nskin = \"NoSuchObject\"\nteeth = \"X\"\n",
    )
    .unwrap();
    let o = bin()
        .arg("check")
        .arg(&m)
        .arg(&sem)
        .args(["--format", "json"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    assert_eq!(v["ok"], false);
    let diags = v["diagnostics"].as_array().unwrap();
    assert!(!diags.is_empty());
    assert!(
        diags.iter().all(|d| d["location"]
            .as_str()
            .is_some_and(|l| l.contains("bad.toml:"))),
        "{diags:?}"
    );
}

#[test]
fn inspect_reads_what_build_wrote() {
    let (m, s) = small_head();
    let dir = tempfile::tempdir().unwrap();
    for ext in ["fdt", "wrl", "json"] {
        let out = dir.path().join(format!("head.{ext}"));
        assert!(build(&m, &s, &out, &["-q"]).status.success());
        let o = bin().arg("inspect").arg(&out).output().unwrap();
        assert!(
            o.status.success(),
            "{ext}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(text.contains("small-head"), "{ext}: {text}");
    }
    let o = bin()
        .arg("inspect")
        .arg(dir.path().join("nope.fdt"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

/// Runs the binary with its standard output a pipe whose reading end is closed before the
/// output comes (`fdt-build … | head -c0`): the exit code and what it said on stderr.
fn run_into_closed_pipe(args: &[&std::ffi::OsStr]) -> (Option<i32>, String) {
    use std::process::Stdio;
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("fdt-build"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("waits");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_reader_that_stops_early_is_not_an_error() {
    let (m, s) = small_head();
    let dir = tempfile::tempdir().unwrap();
    let fdt = dir.path().join("head.fdt");
    assert!(build(&m, &s, &fdt, &["-q"]).status.success());
    let cases: [Vec<&std::ffi::OsStr>; 3] = [
        // A build to standard output (megabytes of BIFS text).
        vec![
            m.as_os_str(),
            s.as_os_str(),
            "-o".as_ref(),
            "-".as_ref(),
            "--format".as_ref(),
            "bt".as_ref(),
            "-q".as_ref(),
        ],
        vec!["inspect".as_ref(), fdt.as_os_str()],
        vec!["check".as_ref(), m.as_os_str(), s.as_os_str()],
    ];
    for args in cases {
        let (code, stderr) = run_into_closed_pipe(&args);
        assert_eq!(code, Some(0), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(!stderr.contains("Broken pipe"), "{args:?}: {stderr}");
    }
}
