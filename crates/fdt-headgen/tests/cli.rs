//! The `fdt-headgen` command: writes the committed model, and fails clearly on bad input
//! without leaving a partial output file.

use std::path::Path;
use std::process::Command;

fn repo(p: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

fn headgen() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fdt-headgen"))
}

#[test]
fn writes_the_committed_reference_head() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("head.wrl");
    let st = headgen()
        .arg(repo("models/mediapipe-face/mediapipe-face.obj"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert!(st.stderr.is_empty());
    let written = std::fs::read(&out).unwrap();
    let committed = std::fs::read(repo("models/reference-head/reference-head.wrl")).unwrap();
    assert!(written == committed);
}

#[test]
fn a_face_of_another_topology_is_refused_with_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("tri.obj");
    std::fs::write(&input, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let out = dir.path().join("head.wrl");
    let st = headgen().arg(&input).arg("-o").arg(&out).output().unwrap();
    assert_eq!(st.status.code(), Some(1));
    let msg = String::from_utf8_lossy(&st.stderr);
    assert!(msg.contains("error:") && msg.contains("468"), "{msg}");
    assert!(!out.exists());
}

#[test]
fn a_broken_obj_names_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("bad.obj");
    std::fs::write(&input, "v 0 0 0\nv 1 zero 0\n").unwrap();
    let st = headgen().arg(&input).output().unwrap();
    assert_eq!(st.status.code(), Some(1));
    let msg = String::from_utf8_lossy(&st.stderr);
    assert!(msg.contains("line 2") && msg.contains("`zero`"), "{msg}");
}

#[test]
fn missing_input_and_bad_arguments_exit_2() {
    let st = headgen().arg(repo("no/such/face.obj")).output().unwrap();
    assert_eq!(st.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&st.stderr).contains("cannot read"));
    let st = headgen().output().unwrap();
    assert_eq!(st.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&st.stderr).contains("usage"));
}
