//! Every shipped model, compiled and written in every format: each output reads back to the same
//! tables, the plain-VRML97 flavour passes `tovrmlx3d` with no stderr output, and the glTF
//! passes the Khronos validator with zero errors.

use fdt_build::{CompileOptions, Format, Session};
use std::path::{Path, PathBuf};
use std::process::Command;

const MODELS: &[(&str, &str)] = &[
    (
        "models/mediapipe-face/mediapipe-face.obj",
        "models/mediapipe-face/semantics.toml",
    ),
    (
        "models/reference-head/reference-head.wrl",
        "models/reference-head/semantics.toml",
    ),
];

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true")
}

/// True when `program` runs; otherwise prints a visible skip (and fails under `CI=true`).
fn available(program: &str, probe: &[&str], what: &str) -> bool {
    if Command::new(program).args(probe).output().is_ok() {
        return true;
    }
    let msg = format!("SKIPPED: {what} ({program} not installed)");
    assert!(!ci(), "{msg} (CI=true)");
    eprintln!("{msg}");
    false
}

#[test]
fn shipped_models_round_trip_and_pass_the_validators() {
    let dir = tempfile::tempdir().unwrap();
    let tovrml = available("tovrmlx3d", &["--version"], "VRML97 check");
    let validator_dir = repo().join("tests/gltf-validate");
    let gltf_ok = available("node", &["--version"], "glTF validation")
        && (validator_dir.join("node_modules/gltf-validator").is_dir() || {
            let msg = "SKIPPED: glTF validation (run `npm install` in tests/gltf-validate)";
            assert!(!ci(), "{msg} (CI=true)");
            eprintln!("{msg}");
            false
        });
    for (mesh, sem) in MODELS {
        let mut session = Session::new();
        let model = fdt_build::load_model(&mut session, &repo().join(mesh), &repo().join(sem))
            .unwrap_or_else(|_| {
                panic!(
                    "{mesh}: {}",
                    session.sources.render_all(&session.diagnostics)
                )
            });
        let compiled = fdt_build::compile(&model, &CompileOptions::default());
        assert!(!compiled.tables.tables.is_empty(), "{mesh}: no tables");
        let render = |f: Format| {
            fdt_build::render_output(&model, &compiled, f)
                .unwrap_or_else(|e| panic!("{mesh} {f:?}: {e:?}"))
        };

        // .fdt
        let fdt = fdt_table::read_fdt(&render(Format::Fdt)).expect("the .fdt reads back");
        assert_eq!(fdt.tables, compiled.tables, "{mesh}: .fdt round trip");

        // JSON
        let json = String::from_utf8(render(Format::Json)).unwrap();
        let doc = fdt_formats::json::read(&json).expect("the JSON reads back");
        assert_eq!(doc.tables, compiled.tables, "{mesh}: JSON round trip");

        // MPEG-4 scene, both BIFS-text flavours and the VRML97 one.
        for f in [Format::Wrl, Format::Bt, Format::Vrml97] {
            let text = String::from_utf8(render(f)).unwrap();
            let mut sources = fdt_diag::SourceMap::new();
            let file = sources.add("out", text.clone());
            let (_, tables, _) = fdt_formats::mpeg4_vrml::read(&text, file, &sources)
                .unwrap_or_else(|d| panic!("{mesh} {f:?}: {}", sources.render_all(&d)));
            assert_eq!(tables, compiled.tables, "{mesh}: {f:?} round trip");
            if f == Format::Vrml97 && tovrml {
                let path = dir.path().join("out.wrl");
                std::fs::write(&path, &text).unwrap();
                let o = Command::new("tovrmlx3d")
                    .arg(&path)
                    .arg("--encoding=classic")
                    .output()
                    .unwrap();
                assert!(
                    o.stderr.is_empty(),
                    "{mesh}: tovrmlx3d complains:\n{}",
                    String::from_utf8_lossy(&o.stderr)
                );
            }
        }

        // glTF
        if gltf_ok {
            let path = dir.path().join("out.glb");
            std::fs::write(&path, render(Format::Glb)).unwrap();
            let o = Command::new("node")
                .arg(validator_dir.join("validate.mjs"))
                .arg(&path)
                .output()
                .unwrap();
            let text = String::from_utf8_lossy(&o.stdout);
            assert!(o.status.success(), "{mesh}: glTF validator:\n{text}");
            assert!(
                text.contains(": 0 error(s)"),
                "{mesh}: glTF validator:\n{text}"
            );
        }
    }
}
