//! `fdt-build play`'s fold count and `--explain-folds`: the frames that turn triangles over,
//! taken apart, on the MediaPipe face with a stream made to fold it
//! (tests/fap/explain-folds.fap: a pair of FAPs that folds only together, a FAP that folds
//! alone, and one that holds it back), on a stream that folds nothing, and on a head turned
//! rigidly past a right angle.

use std::path::{Path, PathBuf};

use assert_cmd::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs `play --explain-folds` on the MediaPipe face; returns standard output and error.
fn explain(fap: impl AsRef<Path>) -> (String, String) {
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::cargo_bin("fdt-build")
        .unwrap()
        .arg("play")
        .arg(repo().join("models/mediapipe-face/mediapipe-face.obj"))
        .arg(repo().join("models/mediapipe-face/semantics.toml"))
        .arg("--fap")
        .arg(repo().join(fap.as_ref()))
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
    // Frame 3: the outer lower lip (52) holds the band back from what the inner (5) folds.
    let frame3 = out.split("frame 3").nth(1).unwrap();
    assert!(
        frame3.contains("countering (triangles without it): 52 raise_b_midlip_o (18)"),
        "{out}"
    );
    // The explanation counts what `play` counts.
    let total: usize = err
        .split(" triangle flips")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .expect("play's count");
    assert!(total > 0, "{err}");
    assert!(
        out.contains(&format!("3 folding frames, {total} triangle-frames")),
        "{out}\n{err}"
    );
}

#[test]
fn a_stream_that_folds_nothing_says_so() {
    let (out, err) = explain("tests/fap/xface/joy.fap");
    assert_eq!(out, "no frame turns a triangle over\n");
    assert!(err.contains("; 0 triangle flips"), "{err}");
}

/// The count measures the tables' deformation, in each mesh's own coordinates: the head turned
/// past a right angle by its Transforms (yaw 103°, then pitch 103° with roll 52°) turns no
/// triangle over, where compared in the world half the face's normals turn by more than 90°
/// (1 022 counted so before).
#[test]
fn a_head_turned_past_a_right_angle_turns_no_triangle_over() {
    let tmp = tempfile::tempdir().unwrap();
    let fap = tmp.path().join("turn.fap");
    let mask = |on: &[usize]| -> String {
        (1..=68)
            .map(|k| if on.contains(&k) { "1" } else { "0" })
            .collect::<Vec<_>>()
            .join(" ")
    };
    let text = format!(
        "2.1 turn 25 2\n{}\n0 180000\n{}\n1 180000 0 90000\n",
        mask(&[49]),
        mask(&[48, 49, 50])
    );
    std::fs::write(&fap, text).unwrap();
    let (out, err) = explain(&fap);
    assert!(err.contains("played 2 frames"), "{err}");
    assert!(err.contains("; 0 triangle flips"), "{err}");
    assert_eq!(out, "no frame turns a triangle over\n");
}
