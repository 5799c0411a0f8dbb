//! `fdt-build play --explain-folds`: the frames that turn triangles over, taken apart, on the
//! MediaPipe face with a stream made to fold it (tests/fap/explain-folds.fap: a pair of FAPs
//! that folds only together, and a FAP that folds alone), and on a stream that folds nothing.

use std::path::{Path, PathBuf};

use assert_cmd::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs `play --explain-folds` on the MediaPipe face; returns standard output and error.
fn explain(fap: &str) -> (String, String) {
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::cargo_bin("fdt-build")
        .unwrap()
        .arg("play")
        .arg(repo().join("models/mediapipe-face/mediapipe-face.obj"))
        .arg(repo().join("models/mediapipe-face/semantics.toml"))
        .arg("--fap")
        .arg(repo().join(fap))
        .arg("-o")
        .arg(tmp.path().join("out.glb"))
        .arg("--explain-folds")
        .arg("-j")
        .arg("1")
        .assert()
        .success();
    let o = out.get_output();
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn a_pair_that_folds_only_together_is_named_with_the_fap_that_folds_alone() {
    let (out, err) = explain("tests/fap/explain-folds.fap");
    insta::assert_snapshot!("explain_folds_mediapipe", out);
    // Frame 1: the lip corners 12 and 59 fold together, neither alone, and FAP 31 (sent in
    // every frame) takes no part.
    let frame1 = out.split("frame 2").next().unwrap();
    assert!(
        frame1.contains("alone: none turns a triangle over"),
        "{out}"
    );
    assert!(
        frame1.contains("12 raise_l_cornerlip (0), 59 raise_l_cornerlip_o (0)"),
        "{out}"
    );
    assert!(!frame1.contains("31 raise_l_i_eyebrow"), "{out}");
    // The explanation counts what `play` counts.
    let total: usize = err
        .split(" triangle flips")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .expect("play's count");
    assert!(total > 0, "{err}");
    assert!(
        out.contains(&format!("2 folding frames, {total} triangle-frames")),
        "{out}\n{err}"
    );
}

#[test]
fn a_stream_that_folds_nothing_says_so() {
    let (out, err) = explain("tests/fap/xface/joy.fap");
    assert_eq!(out, "no frame turns a triangle over\n");
    assert!(err.contains("; 0 triangle flips"), "{err}");
}
