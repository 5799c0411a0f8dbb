//! Depfiles: `--depfile` lists every input a build read, and ninja reads it.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The Inline'd test head copied into a fresh folder: head.wrl, parts/small-head.wrl,
/// semantics.toml.
fn inline_head() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("parts")).unwrap();
    for f in ["head.wrl", "semantics.toml", "parts/small-head.wrl"] {
        std::fs::copy(
            repo().join("tests/batch/inline-head").join(f),
            dir.path().join(f),
        )
        .unwrap();
    }
    dir
}

#[test]
fn single_build_depfile_lists_model_inlines_and_semantics() {
    let dir = inline_head();
    Command::cargo_bin("fdt-build")
        .unwrap()
        .current_dir(dir.path())
        .args([
            "head.wrl",
            "semantics.toml",
            "-o",
            "out.fdt",
            "--depfile",
            "out.fdt.d",
            "-q",
        ])
        .assert()
        .success();
    let text = std::fs::read_to_string(dir.path().join("out.fdt.d")).unwrap();
    assert_eq!(
        text,
        "out.fdt: \\\n  head.wrl \\\n  parts/small-head.wrl \\\n  semantics.toml\n"
    );
}

#[test]
fn batch_depfile_lists_the_manifest_and_every_models_inputs() {
    let dir = inline_head();
    std::fs::write(
        dir.path().join("my models.toml"),
        "[[model]]\nname = \"h\"\nmesh = \"head.wrl\"\nsemantics = \"semantics.toml\"\noutputs = [\"o/h.fdt\", \"o/h.json\"]\n",
    )
    .unwrap();
    for _ in 0..2 {
        // The second run is fresh: the depfile comes from the recorded inputs, and is the same.
        Command::cargo_bin("fdt-build")
            .unwrap()
            .current_dir(dir.path())
            .args(["batch", "my models.toml", "--depfile", "b.d", "-q"])
            .assert()
            .success();
        let text = std::fs::read_to_string(dir.path().join("b.d")).unwrap();
        assert_eq!(
            text,
            "o/h.fdt o/h.json: \\\n  my\\ models.toml \\\n  head.wrl \\\n  parts/small-head.wrl \\\n  semantics.toml\n"
        );
    }
}

/// Whether ninja can run here; in CI (`CI=true`) it must.
fn have_ninja() -> bool {
    let ok = std::process::Command::new("ninja")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "ninja is required in CI (apt-get install ninja-build)"
        );
        println!("SKIPPED: ninja not installed");
    }
    ok
}

fn ninja(dir: &Path) -> String {
    let out = std::process::Command::new("ninja")
        .current_dir(dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    text
}

#[test]
fn ninja_rebuilds_when_an_inlined_file_changes() {
    if !have_ninja() {
        return;
    }
    let dir = inline_head();
    let exe = assert_cmd::cargo::cargo_bin("fdt-build");
    std::fs::write(
        dir.path().join("build.ninja"),
        format!(
            "rule fdt\n  command = {} $in -o $out --depfile $out.d -q\n  depfile = $out.d\n  deps = gcc\n\n\
             build out/head.fdt: fdt head.wrl semantics.toml\n",
            exe.display()
        ),
    )
    .unwrap();
    std::fs::create_dir_all(dir.path().join("out")).unwrap();
    assert!(ninja(dir.path()).contains("[1/1]"));
    assert!(dir.path().join("out/head.fdt").exists());
    assert!(ninja(dir.path()).contains("no work to do"));
    // ninja took the Inline'd file from the depfile.
    let deps = std::process::Command::new("ninja")
        .current_dir(dir.path())
        .args(["-t", "deps"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&deps.stdout).contains("parts/small-head.wrl"));
    // Edit the Inline'd file (with a later mtime) and ninja rebuilds.
    std::thread::sleep(std::time::Duration::from_millis(1100));
    let p = dir.path().join("parts/small-head.wrl");
    let mut s = std::fs::read_to_string(&p).unwrap();
    s.push_str("\n# edited\n");
    std::fs::write(&p, s).unwrap();
    assert!(ninja(dir.path()).contains("[1/1]"));
    assert!(ninja(dir.path()).contains("no work to do"));
}
