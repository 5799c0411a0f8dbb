//! `fdt-build batch`: many models, parallel, incremental; failures reported per model.

use assert_cmd::Command;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A tree of three small models: `a/` and `b/` (the small test head), `c/` (the same head read
/// through an Inline, in `c/parts/`), and a manifest `models.toml` building all three.
fn tree() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let r = repo();
    for m in ["a", "b"] {
        std::fs::create_dir_all(dir.path().join(m)).unwrap();
        std::fs::copy(
            r.join("tests/heads/small-head.wrl"),
            dir.path().join(m).join("head.wrl"),
        )
        .unwrap();
        std::fs::copy(
            r.join("tests/heads/small-head.toml"),
            dir.path().join(m).join("semantics.toml"),
        )
        .unwrap();
    }
    std::fs::create_dir_all(dir.path().join("c/parts")).unwrap();
    for f in ["head.wrl", "semantics.toml", "parts/small-head.wrl"] {
        std::fs::copy(
            r.join("tests/batch/inline-head").join(f),
            dir.path().join("c").join(f),
        )
        .unwrap();
    }
    write_manifest(dir.path(), "");
    dir
}

fn write_manifest(dir: &Path, b_extra: &str) {
    let text = format!(
        "[defaults]\nout_dir = \"out\"\nformats = [\"fdt\", \"json\"]\n\n\
         [[model]]\nname = \"a\"\nmesh = \"a/head.wrl\"\nsemantics = \"a/semantics.toml\"\n\n\
         [[model]]\nname = \"b\"\nmesh = \"b/head.wrl\"\nsemantics = \"b/semantics.toml\"\n{b_extra}\n\
         [[model]]\nname = \"c\"\nmesh = \"c/head.wrl\"\nsemantics = \"c/semantics.toml\"\n"
    );
    std::fs::write(dir.join("models.toml"), text).unwrap();
}

/// Runs a JSON batch in `dir`; returns the exit code and the status of each model by name.
fn run_json(dir: &Path, args: &[&str]) -> (i32, Vec<(String, String)>, Vec<Value>) {
    let out = Command::cargo_bin("fdt-build")
        .unwrap()
        .current_dir(dir)
        .arg("batch")
        .args(args)
        .args(["--message-format", "json"])
        .output()
        .unwrap();
    let lines: Vec<Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let mut status: Vec<(String, String)> = lines
        .iter()
        .filter(|v| v["reason"] == "model-finished")
        .map(|v| {
            (
                v["model"].as_str().unwrap().to_string(),
                v["status"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    status.sort();
    (out.status.code().unwrap(), status, lines)
}

fn st(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
    pairs
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect()
}

fn append(path: &Path, text: &str) {
    let mut s = std::fs::read_to_string(path).unwrap();
    s.push_str(text);
    std::fs::write(path, s).unwrap();
}

#[test]
fn changed_input_rebuilds_exactly_the_models_that_depend_on_it() {
    let dir = tree();
    let d = dir.path();
    let (code, s, _) = run_json(d, &["models.toml", "-j", "2"]);
    assert_eq!(code, 0);
    assert_eq!(s, st(&[("a", "built"), ("b", "built"), ("c", "built")]));
    let before = std::fs::read(d.join("out/a.fdt")).unwrap();

    // An unchanged tree rebuilds nothing and leaves the outputs as they were.
    let (code, s, _) = run_json(d, &["models.toml", "-j", "2"]);
    assert_eq!(code, 0);
    assert_eq!(s, st(&[("a", "fresh"), ("b", "fresh"), ("c", "fresh")]));
    assert_eq!(std::fs::read(d.join("out/a.fdt")).unwrap(), before);

    // The semantics of a.
    append(&d.join("a/semantics.toml"), "\n# edited\n");
    let (_, s, _) = run_json(d, &["models.toml"]);
    assert_eq!(s, st(&[("a", "built"), ("b", "fresh"), ("c", "fresh")]));

    // A file c Inlines.
    append(&d.join("c/parts/small-head.wrl"), "\n# edited\n");
    let (_, s, _) = run_json(d, &["models.toml"]);
    assert_eq!(s, st(&[("a", "fresh"), ("b", "fresh"), ("c", "built")]));

    // An option of b.
    write_manifest(d, "high_level = false\n");
    let (_, s, _) = run_json(d, &["models.toml"]);
    assert_eq!(s, st(&[("a", "fresh"), ("b", "built"), ("c", "fresh")]));

    // An output touched by hand, or a lost record, is rebuilt.
    append(&d.join("out/a.json"), " ");
    std::fs::remove_file(d.join("out/c.fdt.fdt-build.json")).unwrap();
    let (_, s, _) = run_json(d, &["models.toml"]);
    assert_eq!(s, st(&[("a", "built"), ("b", "fresh"), ("c", "built")]));

    // A .fdt written by the single-model command (all-zero hash in the header) is stale.
    Command::cargo_bin("fdt-build")
        .unwrap()
        .current_dir(d)
        .args(["b/head.wrl", "b/semantics.toml", "-o", "out/b.fdt", "-q"])
        .assert()
        .success();
    let (_, s, _) = run_json(d, &["models.toml"]);
    assert_eq!(s, st(&[("a", "fresh"), ("b", "built"), ("c", "fresh")]));

    // --force rebuilds everything.
    let (_, s, _) = run_json(d, &["models.toml", "--force"]);
    assert_eq!(s, st(&[("a", "built"), ("b", "built"), ("c", "built")]));
}

#[test]
fn the_fdt_header_carries_the_build_key_of_its_sidecar() {
    let dir = tree();
    let (code, _, _) = run_json(dir.path(), &["models.toml"]);
    assert_eq!(code, 0);
    let bytes = std::fs::read(dir.path().join("out/a.fdt")).unwrap();
    let header = fdt_table::read_fdt_header(&bytes).unwrap();
    assert_ne!(header.input_hash, [0; 32]);
    let record = fdt_build::cache::read_record(&dir.path().join("out/a.fdt")).unwrap();
    assert_eq!(record.key, fdt_build::cache::hex(&header.input_hash));
    let inputs: Vec<&str> = record
        .inputs
        .iter()
        .map(|i| i.path.to_str().unwrap())
        .collect();
    assert_eq!(inputs, ["a/head.wrl", "a/semantics.toml"]);
    // The JSON output gets a sidecar too, with another key (the format is part of it).
    let json = fdt_build::cache::read_record(&dir.path().join("out/a.json")).unwrap();
    assert_ne!(json.key, record.key);
}

#[test]
fn a_broken_model_fails_alone_with_its_location() {
    let dir = tree();
    let d = dir.path();
    std::fs::copy(
        repo().join("tests/batch/broken-semantics.toml"),
        d.join("b/semantics.toml"),
    )
    .unwrap();
    let out = Command::cargo_bin("fdt-build")
        .unwrap()
        .current_dir(d)
        .args(["batch", "models.toml", "-j", "2"])
        .output()
        .unwrap();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("b/semantics.toml:23:37"), "{stderr}");
    assert!(stderr.contains("vertex 99999 is out of range"), "{stderr}");
    assert!(stderr.contains("error: b failed"), "{stderr}");
    assert!(
        stderr.contains("batch: 2 built, 0 fresh, 1 failed"),
        "{stderr}"
    );
    for f in ["out/a.fdt", "out/a.json", "out/c.fdt", "out/c.json"] {
        assert!(d.join(f).exists(), "{f}");
    }
    assert!(!d.join("out/b.fdt").exists());
    // Fixed, it builds; the others stay fresh.
    std::fs::copy(
        repo().join("tests/heads/small-head.toml"),
        d.join("b/semantics.toml"),
    )
    .unwrap();
    let (code, s, _) = run_json(d, &["models.toml"]);
    assert_eq!(code, 0);
    assert_eq!(s, st(&[("a", "fresh"), ("b", "built"), ("c", "fresh")]));
}

#[test]
fn fail_fast_stops_starting_models() {
    let dir = tree();
    let d = dir.path();
    std::fs::copy(
        repo().join("tests/batch/broken-semantics.toml"),
        d.join("a/semantics.toml"),
    )
    .unwrap();
    let (code, s, _) = run_json(d, &["models.toml", "-j", "1", "--fail-fast"]);
    assert_eq!(code, 1);
    assert_eq!(
        s,
        st(&[("a", "failed"), ("b", "skipped"), ("c", "skipped")])
    );
    assert!(!d.join("out/b.fdt").exists());
}

#[test]
fn a_manifest_error_points_into_the_manifest() {
    let dir = tree();
    std::fs::write(
        dir.path().join("models.toml"),
        "[[model]]\nmesh = \"a/head.wrl\"\nsemantic = \"a/semantics.toml\"\n",
    )
    .unwrap();
    let out = Command::cargo_bin("fdt-build")
        .unwrap()
        .current_dir(dir.path())
        .args(["batch", "models.toml"])
        .output()
        .unwrap();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("models.toml:3:1"), "{stderr}");
    assert!(stderr.contains("semantic"), "{stderr}");
}

#[test]
fn pairs_build_the_same_bytes_with_any_job_count() {
    let dir = tree();
    let d = dir.path();
    let pairs = [
        "a/head.wrl",
        "a/semantics.toml",
        "c/head.wrl",
        "c/semantics.toml",
    ];
    let mut j1 = vec!["--out-dir", "j1", "--format", "fdt,json", "-j", "1"];
    j1.extend(pairs);
    let mut j2 = vec!["--out-dir", "j2", "--format", "fdt,json", "-j", "2"];
    j2.extend(pairs);
    // a/head.wrl and c/head.wrl share a stem: their outputs would collide.
    let (code, _, _) = run_json(d, &j1);
    assert_eq!(code, 2);
    std::fs::rename(d.join("c/head.wrl"), d.join("c/inline-head.wrl")).unwrap();
    let fix = |v: &mut Vec<&str>| {
        for x in v.iter_mut() {
            if *x == "c/head.wrl" {
                *x = "c/inline-head.wrl";
            }
        }
    };
    fix(&mut j1);
    fix(&mut j2);
    assert_eq!(run_json(d, &j1).0, 0);
    assert_eq!(run_json(d, &j2).0, 0);
    for f in [
        "head.fdt",
        "head.json",
        "inline-head.fdt",
        "inline-head.json",
    ] {
        assert_eq!(
            std::fs::read(d.join("j1").join(f)).unwrap(),
            std::fs::read(d.join("j2").join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn batch_over_the_shipped_models() {
    // Every model in models/, built once into FaceDefTables and JSON; FAPs restricted to a few
    // so the debug-build test stays short (the benchmark builds them whole).
    let dir = tempfile::tempdir().unwrap();
    let models = repo().join("models");
    let mut text = String::from(
        "[defaults]\nout_dir = \"out\"\nformats = [\"fdt\", \"json\"]\nhigh_level = false\nfaps = [3, 19, 31, 48]\n",
    );
    let mut names = Vec::new();
    for e in std::fs::read_dir(&models).unwrap() {
        let p = e.unwrap().path();
        if !p.join("semantics.toml").exists() {
            continue;
        }
        let name = p.file_name().unwrap().to_str().unwrap().to_string();
        let mesh = std::fs::read_dir(&p)
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|m| {
                let n = m.file_name().unwrap().to_str().unwrap();
                n.starts_with(&name) && !n.ends_with(".md")
            })
            .unwrap();
        text.push_str(&format!(
            "\n[[model]]\nname = \"{name}\"\nmesh = {:?}\nsemantics = {:?}\n",
            mesh.to_str().unwrap(),
            p.join("semantics.toml").to_str().unwrap()
        ));
        names.push(name);
    }
    assert!(names.len() >= 2, "{names:?}");
    std::fs::write(dir.path().join("models.toml"), text).unwrap();
    let (code, s, lines) = run_json(dir.path(), &["models.toml", "-j", "2"]);
    assert_eq!(code, 0, "{lines:?}");
    assert!(s.iter().all(|(_, st)| st == "built"), "{s:?}");
    for n in &names {
        let bytes = std::fs::read(dir.path().join("out").join(format!("{n}.fdt"))).unwrap();
        assert!(fdt_table::read_fdt(&bytes).is_ok(), "{n}");
    }
    let (_, s, _) = run_json(dir.path(), &["models.toml", "-j", "2"]);
    assert!(s.iter().all(|(_, st)| st == "fresh"), "{s:?}");
}
