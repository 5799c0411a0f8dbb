//! Shared helpers of the skin tests: the shipped MediaPipe face, compiled once per test binary.
#![allow(dead_code)]

use fdt_diag::SourceMap;
use fdt_model::{CompileOptions, Compiled, Context, compile};
use fdt_semantics::FaceModel;
use std::path::PathBuf;
use std::sync::OnceLock;

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Loads a shipped model (`models/<name>/<name>.obj` with its `semantics.toml`).
pub fn load_model(name: &str, file: &str) -> FaceModel {
    let dir = repo().join("models").join(name);
    let mut sources = SourceMap::new();
    let (scene, _) = match fdt_scene::load::load(&dir.join(file), &mut sources) {
        Ok(s) => s,
        Err(e) => panic!("cannot load {name}: {e:?}"),
    };
    let (sem, _) = match fdt_semantics::load_semantics(&dir.join("semantics.toml"), &mut sources) {
        Ok(s) => s,
        Err(e) => panic!("cannot read the semantics of {name}: {e:?}"),
    };
    match fdt_semantics::resolve(scene, &sem, &sources) {
        Ok((m, _)) => m,
        Err(d) => panic!("{}", sources.render_all(&d)),
    }
}

/// The MediaPipe canonical face (mouth and eyes closed by triangles).
pub fn mediapipe() -> &'static FaceModel {
    static M: OnceLock<FaceModel> = OnceLock::new();
    M.get_or_init(|| load_model("mediapipe-face", "mediapipe-face.obj"))
}

/// The MediaPipe face compiled with the default options (low-level FAPs only).
pub fn mediapipe_compiled() -> &'static Compiled {
    static C: OnceLock<Compiled> = OnceLock::new();
    C.get_or_init(|| {
        compile(
            mediapipe(),
            &CompileOptions {
                high_level: false,
                ..CompileOptions::default()
            },
        )
    })
}

/// A context over the MediaPipe face.
pub fn mediapipe_ctx() -> Context<'static> {
    Context::new(mediapipe())
}
