//! Every shipped model, compiled and written in every format: each output reads back to the same
//! tables, the plain-VRML97 flavour passes `tovrmlx3d` with no stderr output, and the glTF
//! passes the Khronos validator with zero errors.

use fdt_build::{CompileOptions, Format, Session};
use fdt_testkit::tool::{self, TOVRMLX3D};
use fdt_testkit::validators;
use std::path::PathBuf;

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
    fdt_testkit::repo_root()
}

/// The file stem of a model path, so a failing validator report names the model.
fn compiled_name(mesh: &str) -> &str {
    let file = mesh.rsplit('/').next().unwrap_or(mesh);
    file.split('.').next().unwrap_or(file)
}

#[test]
fn shipped_models_round_trip_and_pass_the_validators() {
    let dir = tempfile::tempdir().unwrap();
    let tovrml = tool::require(&TOVRMLX3D, "VRML97 check");
    let mut glbs = Vec::new();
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
                validators::tovrmlx3d(&path).assert_silent(&format!("{mesh} as VRML97"));
            }
        }

        // glTF: validated together below (one node start).
        let path = dir.path().join(format!("{}.glb", compiled_name(mesh)));
        std::fs::write(&path, render(Format::Glb)).unwrap();
        glbs.push(path);
    }
    if let Some(report) = validators::gltf_validator(&glbs, "glTF validation") {
        report.assert_valid(&glbs);
    }
}
