//! `fdt-build explain` on the small test head: which FAPs move a vertex, with what weight and
//! why, for a lip FP, an upper-lid FP, a centroid FP, an eyeball vertex and a corner of the
//! mask; and clear errors for names the model does not have. On the MediaPipe face: a lip
//! vertex that the fold guards move off the skin, and how.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn small_head() -> (PathBuf, PathBuf) {
    let r = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    (
        r.join("tests/heads/small-head.wrl"),
        r.join("tests/heads/small-head.toml"),
    )
}

fn explain(args: &[&str]) -> std::process::Output {
    let (m, s) = small_head();
    Command::cargo_bin("fdt-build")
        .unwrap()
        .arg("explain")
        .arg(m)
        .arg(s)
        .args(args)
        .output()
        .unwrap()
}

fn ok(args: &[&str]) -> String {
    let o = explain(args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn the_lower_lip_fp_is_moved_by_the_jaw_and_the_lip_faps() {
    let out = ok(&["--vertex", "Skin:286"]);
    assert!(out.contains("feature point 2.3"), "{out}");
    assert!(out.contains("FAP 3 open_jaw (rotate)"), "{out}");
    // The upper-lip FAPs never move the lower lip's FP.
    assert!(!out.contains("FAP 4 lower_t_midlip"), "{out}");
    insta::assert_snapshot!("explain_lower_lip", out);
}

#[test]
fn the_upper_lid_fp_is_its_lid_faps_feature_point() {
    let out = ok(&["--vertex", "SkinMesh:100"]);
    assert!(out.contains("feature point 3.1"), "{out}");
    insta::assert_snapshot!("explain_upper_lid", out);
}

#[test]
fn a_centroid_fp_is_explained_at_its_nearest_skin_vertex() {
    let out = ok(&["--fp", "3.7"]);
    assert!(out.contains("is a centroid, not a vertex"), "{out}");
    insta::assert_snapshot!("explain_fp_3_7", out);
}

#[test]
fn an_eyeball_vertex_moves_with_its_transforms() {
    let out = ok(&["--vertex", "LeftEyeball:0"]);
    assert!(out.contains("below the Transform"), "{out}");
    insta::assert_snapshot!("explain_eyeball", out);
}

#[test]
fn json_explanations_carry_weights_and_regions() {
    let out = ok(&["--vertex", "Skin:286", "--format", "json"]);
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["mesh"], "SkinMesh");
    assert_eq!(doc["vertex"], 286);
    let movers = doc["moved_by"].as_array().unwrap();
    let jaw = movers.iter().find(|m| m["fap"] == 3).unwrap();
    assert_eq!(jaw["why"]["why"], "rotated");
    assert!(jaw["region"].as_str().unwrap().contains("seam"));
    for m in movers {
        let w = &m["weight"];
        assert!(w.is_null() || (w.as_f64().unwrap() > 0.0 && w.as_f64().unwrap() <= 1.0));
    }
}

#[test]
fn unknown_names_and_bad_queries_are_explained() {
    let o = explain(&["--vertex", "Nope:1"]);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("no mesh or object is called `Nope`") && e.contains("SkinMesh"),
        "{e}"
    );

    let o = explain(&["--vertex", "LeftEye:0"]);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("name one: LeftEyeball, LeftPupil"), "{e}");

    let o = explain(&["--vertex", "Skin:99999"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("out of range"));

    let o = explain(&["--vertex", "Skin"]);
    assert_eq!(o.status.code(), Some(2));
    let o = explain(&["--fp", "99.1"]);
    assert_ne!(o.status.code(), Some(0));
    let o = explain(&[]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "one of --vertex and --fp is required"
    );
}

/// On the MediaPipe face the upper lip lowered by FAP 4 crosses the lip's curl: its vertex 11
/// follows the FP's depth by its weight rather than the skin, and `explain` says so under that
/// FAP (docs/report.md, "The shipped models' standing warnings"), in text and in JSON.
#[test]
fn a_vertex_the_fold_guards_move_off_the_skin_says_how() {
    let r = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let run = |format: &str| {
        let o = Command::cargo_bin("fdt-build")
            .unwrap()
            .arg("explain")
            .arg(r.join("models/mediapipe-face/mediapipe-face.obj"))
            .arg(r.join("models/mediapipe-face/semantics.toml"))
            .args(["--vertex", "mediapipe-face:11", "--format", format])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0));
        String::from_utf8(o.stdout).unwrap()
    };
    let text = run("text");
    let fap4 = text
        .split("\n  FAP ")
        .find(|s| s.starts_with("4 lower_t_midlip"))
        .unwrap_or_else(|| panic!("{text}"));
    assert!(
        fap4.contains("off the skin: follows the FP's depth by its weight"),
        "{fap4}"
    );
    // A translation has no skin to leave.
    let fap17 = text
        .split("\n  FAP ")
        .find(|s| s.starts_with("17 push_t_lip"))
        .unwrap_or_else(|| panic!("{text}"));
    assert!(!fap17.contains("off the skin"), "{fap17}");
    let doc: serde_json::Value = serde_json::from_str(&run("json")).unwrap();
    let m = doc["moved_by"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["fap"] == 4)
        .unwrap();
    assert_eq!(m["why"]["off_skin"], "follows_depth");
}
