//! The stages of a build, as the benchmarks run them: exactly the calls `fdt-build` makes.
//!
//! | stage        | what it runs                                                      |
//! |--------------|-------------------------------------------------------------------|
//! | `parse_obj`  | read + parse the OBJ file ([`fdt_scene::load::load`])              |
//! | `parse_vrml` | read + parse the VRML97 file                                      |
//! | `load`       | parse the model and `semantics.toml`, resolve ([`fdt_build::load_model`]) |
//! | `compile`    | every FAP, visemes and expressions ([`fdt_build::compile`])       |
//! | `write_fdt`  | serialise the `.fdt` ([`fdt_build::render_output`])               |
//! | `write_wrl`  | serialise the MPEG-4 VRML scene                                   |
//! | `write_glb`  | serialise the binary glTF                                         |
//! | `read_fdt`   | check and read a `.fdt` back ([`fdt_table::read_fdt`])            |
//!
//! [`run_once`] times each stage once (the 2 M-vertex size, where criterion's ten samples
//! would take too long on a shared machine) and records the heap peak of each stage when the
//! binary installs [`crate::alloc::CountingAlloc`].

use crate::alloc;
use crate::face::FaceError;
use crate::files::FaceFiles;
use fdt_build::{CompileOptions, Compiled, FaceModel, Format, Session};
use std::path::Path;
use std::time::{Duration, Instant};

/// Reads and parses a model file into a scene with the project's front end.
pub fn parse(path: &Path) -> Result<fdt_scene::Scene, FaceError> {
    let mut sources = fdt_diag::SourceMap::new();
    match fdt_scene::load::load(path, &mut sources) {
        Ok((scene, _)) => Ok(scene),
        Err(fdt_scene::LoadError::Io { path, message }) => Err(FaceError::Io { path, message }),
        Err(fdt_scene::LoadError::Invalid(d)) => Err(FaceError::Model(sources.render_all(&d))),
    }
}

/// Loads and resolves a model and its semantics as `fdt-build` does.
pub fn load(model: &Path, semantics: &Path) -> Result<FaceModel, FaceError> {
    let mut session = Session::new();
    fdt_build::load_model(&mut session, model, semantics).map_err(|f| {
        let detail = session.sources.render_all(&session.diagnostics);
        FaceError::Model(format!("{f:?}\n{detail}"))
    })
}

/// The compile options of a default `fdt-build` run: every FAP, visemes and expressions.
pub fn compile_options(threads: Option<usize>) -> CompileOptions {
    CompileOptions {
        threads,
        ..CompileOptions::default()
    }
}

/// Serialises a compiled model in `format` as `fdt-build` does.
pub fn render(
    model: &FaceModel,
    compiled: &Compiled,
    format: Format,
) -> Result<Vec<u8>, FaceError> {
    fdt_build::render_output(model, compiled, format)
        .map_err(|f| FaceError::Model(format!("cannot write {format:?}: {f:?}")))
}

/// One stage timed once.
#[derive(Debug, Clone, PartialEq)]
pub struct StageTime {
    /// The stage name (see the module table).
    pub stage: &'static str,
    /// Wall-clock time.
    pub time: Duration,
    /// Bytes the stage read or wrote (input file, output bytes), 0 when not a byte stage.
    pub bytes: usize,
    /// Heap peak during the stage above what was live before it (0 without the counting
    /// allocator).
    pub peak_heap: usize,
}

fn timed<T>(
    stage: &'static str,
    out: &mut Vec<StageTime>,
    f: impl FnOnce() -> Result<(T, usize), FaceError>,
) -> Result<T, FaceError> {
    let before = alloc::live();
    alloc::reset_peak();
    let start = Instant::now();
    let (value, bytes) = f()?;
    let time = start.elapsed();
    out.push(StageTime {
        stage,
        time,
        bytes,
        peak_heap: alloc::peak().saturating_sub(before),
    });
    Ok(value)
}

/// Every stage once on the files of one face, plus the I/O floor of the compile
/// (read the OBJ, write the `.fdt`); the outputs go to `out_dir`.
pub fn run_once(files: &FaceFiles, out_dir: &Path) -> Result<Vec<StageTime>, FaceError> {
    let mut t = Vec::new();
    let io = |path: &Path, e: std::io::Error| FaceError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let obj_len = std::fs::metadata(&files.obj)
        .map_err(|e| io(&files.obj, e))?
        .len() as usize;
    let wrl_len = std::fs::metadata(&files.wrl)
        .map_err(|e| io(&files.wrl, e))?
        .len() as usize;
    drop(timed("parse_obj", &mut t, || {
        Ok((parse(&files.obj)?, obj_len))
    })?);
    drop(timed("parse_vrml", &mut t, || {
        Ok((parse(&files.wrl)?, wrl_len))
    })?);
    let model = timed("load", &mut t, || {
        Ok((load(&files.obj, &files.semantics)?, obj_len))
    })?;
    let compiled = timed("compile", &mut t, || {
        Ok((fdt_build::compile(&model, &compile_options(None)), 0))
    })?;
    let fdt = timed("write_fdt", &mut t, || {
        let b = render(&model, &compiled, Format::Fdt)?;
        let n = b.len();
        Ok((b, n))
    })?;
    for (stage, format) in [("write_wrl", Format::Wrl), ("write_glb", Format::Glb)] {
        drop(timed(stage, &mut t, || {
            let b = render(&model, &compiled, format)?;
            let n = b.len();
            Ok((b, n))
        })?);
    }
    let fdt_path = out_dir.join("face.fdt");
    timed("read_fdt", &mut t, || {
        let file = fdt_table::read_fdt(&fdt)
            .map_err(|e| FaceError::Model(format!("the written .fdt does not read back: {e}")))?;
        drop(file);
        Ok(((), fdt.len()))
    })?;
    timed("io_floor", &mut t, || {
        let n =
            crate::floors::io_floor(&files.obj, &fdt_path, &fdt).map_err(|e| io(&files.obj, e))?;
        Ok(((), n + fdt.len()))
    })?;
    Ok(t)
}
