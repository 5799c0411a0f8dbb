//! `fdt-build explain` on the small test head: which FAPs move a vertex, with what weight and
//! why, for a lip FP, an upper-lid FP, a centroid FP, an eyeball vertex and a corner of the
//! mask; and clear errors for names the model does not have.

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
