//! `--message-format json`: every line parses and follows the documented schema.

use assert_cmd::Command;
use fdt_build::messages::Message;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn check_schema(v: &Value) {
    let obj = v.as_object().expect("each line is an object");
    let keys = |want: &[&str]| {
        let mut have: Vec<&str> = obj.keys().map(String::as_str).collect();
        have.sort();
        let mut want = want.to_vec();
        want.sort();
        assert_eq!(have, want, "{v}");
    };
    match v["reason"].as_str().expect("reason") {
        "diagnostic" => {
            keys(&[
                "reason", "model", "severity", "code", "message", "location", "help", "notes",
                "rendered",
            ]);
            assert!(["error", "warning", "note"].contains(&v["severity"].as_str().unwrap()));
            assert!(v["message"].is_string() && v["rendered"].is_string() && v["notes"].is_array());
            if !v["location"].is_null() {
                assert!(v["location"]["file"].is_string());
                assert!(v["location"]["line"].as_u64().unwrap() >= 1);
                assert!(v["location"]["column"].as_u64().unwrap() >= 1);
            }
        }
        "model-finished" => {
            keys(&[
                "reason",
                "model",
                "status",
                "outputs",
                "inputs",
                "error",
                "duration_ms",
            ]);
            assert!(
                ["built", "fresh", "failed", "skipped"].contains(&v["status"].as_str().unwrap())
            );
            assert!(v["outputs"].is_array() && v["inputs"].is_array());
            assert!(v["duration_ms"].is_u64());
            assert_eq!(
                v["error"].is_null(),
                v["status"] != "failed" && v["status"] != "skipped"
            );
        }
        "batch-finished" => {
            keys(&["reason", "success", "built", "fresh", "failed", "skipped"]);
            assert!(v["success"].is_boolean());
        }
        other => panic!("unknown reason {other}"),
    }
    // The library's type reads every line back.
    let line = v.to_string();
    let m: Message = serde_json::from_str(&line).unwrap();
    assert_eq!(serde_json::to_value(&m).unwrap(), *v);
}

#[test]
fn json_lines_parse_and_follow_the_schema() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(
        repo().join("tests/heads/small-head.wrl"),
        d.join("good.wrl"),
    )
    .unwrap();
    std::fs::copy(
        repo().join("tests/heads/small-head.toml"),
        d.join("good.toml"),
    )
    .unwrap();
    std::fs::copy(repo().join("tests/heads/small-head.wrl"), d.join("bad.wrl")).unwrap();
    std::fs::copy(
        repo().join("tests/batch/broken-semantics.toml"),
        d.join("bad.toml"),
    )
    .unwrap();
    let out = Command::cargo_bin("fdt-build")
        .unwrap()
        .current_dir(d)
        .args([
            "batch",
            "good.wrl",
            "good.toml",
            "bad.wrl",
            "bad.toml",
            "--out-dir",
            "o",
        ])
        .args(["--message-format", "json", "-j", "2"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    for v in &lines {
        check_schema(v);
    }
    let last = lines.last().unwrap();
    assert_eq!(last["reason"], "batch-finished");
    assert_eq!(
        (
            last["success"].clone(),
            last["built"].clone(),
            last["failed"].clone()
        ),
        (false.into(), 1.into(), 1.into())
    );
    let diag = lines
        .iter()
        .find(|v| v["reason"] == "diagnostic" && v["severity"] == "error")
        .expect("the error is reported");
    assert_eq!(diag["model"], "bad");
    assert_eq!(diag["code"], "semantics::vertex-out-of-range");
    assert_eq!(diag["location"]["file"], "bad.toml");
    assert_eq!(
        (
            diag["location"]["line"].as_u64(),
            diag["location"]["column"].as_u64()
        ),
        (Some(23), Some(37))
    );
    let good = lines
        .iter()
        .find(|v| v["reason"] == "model-finished" && v["model"] == "good")
        .unwrap();
    assert_eq!(good["status"], "built");
    assert_eq!(good["outputs"], serde_json::json!(["o/good.fdt"]));
    assert_eq!(good["inputs"], serde_json::json!(["good.wrl", "good.toml"]));
}

#[test]
fn a_manifest_error_is_a_json_diagnostic_too() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.toml"), "[[model]\n").unwrap();
    let out = Command::cargo_bin("fdt-build")
        .unwrap()
        .current_dir(dir.path())
        .args(["batch", "m.toml", "--message-format", "json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let lines: Vec<Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    for v in &lines {
        check_schema(v);
    }
    assert_eq!(lines[0]["reason"], "diagnostic");
    assert_eq!(lines[0]["location"]["file"], "m.toml");
    assert_eq!(lines.last().unwrap()["reason"], "batch-finished");
}
