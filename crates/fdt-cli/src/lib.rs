//! `fdt_build`: the fdt-build compiler as a library.
//!
//! The binary `fdt-build` is a thin shell over these functions; a `build.rs` or another tool can
//! call them directly. The pipeline runs in one direction:
//!
//! 1. [`load_model`]: read the scene (VRML97, OBJ, glTF; [`fdt_scene::load::load`]) and the
//!    `semantics.toml` ([`fdt_semantics::load_semantics`]), then resolve one against the other
//!    ([`fdt_semantics::resolve()`]) into a [`FaceModel`]: roles, feature points, face frame, FAPU.
//! 2. [`compile`]: run the modelers ([`fdt_model`]) over every FAP, giving FaceDefTables.
//! 3. [`render_output`]: serialise the tables (and the scene, for the scene formats) in one of
//!    the [`Format`]s; [`write_atomic`] puts the bytes on disk whole or not at all.
//!
//! For build systems there is a second layer: [`manifest`] lists many models ([`manifest::Batch`]),
//! [`batch::run`] builds them in parallel and skips those whose outputs are up to date (the
//! build keys of [`cache`]), [`depfile`] writes make/ninja depfiles and [`messages`] defines the
//! JSON lines of `--message-format json`. `docs/build-integration.md` shows make, ninja and
//! `build.rs` use.
//!
//! Every stage reports problems as [`fdt_diag::Diagnostic`]s that point into the files read; the
//! [`SourceMap`] in [`Session`] renders them. A stage never prints and never exits.
//!
//! ```no_run
//! use std::path::Path;
//! let mut session = fdt_build::Session::new();
//! let model = fdt_build::load_model(
//!     &mut session,
//!     Path::new("models/reference-head/reference-head.wrl"),
//!     Path::new("models/reference-head/semantics.toml"),
//! ).expect("the model loads");
//! let compiled = fdt_build::compile(&model, &fdt_build::CompileOptions::default());
//! let bytes = fdt_build::render_output(&model, &compiled, fdt_build::Format::Fdt).unwrap();
//! fdt_build::write_atomic(Path::new("out.fdt"), &bytes).unwrap();
//! ```

mod atomic;
pub mod batch;
pub mod cache;
pub mod depfile;
pub mod manifest;
pub mod messages;

pub use atomic::{write_atomic, write_atomic_with};
pub use fdt_formats::Format;
pub use fdt_model::{CompileOptions, Compiled};
pub use fdt_semantics::FaceModel;

use fdt_diag::{Diagnostics, SourceMap};
use fdt_scene::LoadError;
use fdt_semantics::SemanticsError;
use std::path::{Path, PathBuf};

/// The version string written into outputs.
pub const TOOL_VERSION: &str = concat!("fdt-build ", env!("CARGO_PKG_VERSION"));

/// State shared by the stages of one build: the source text of every file read, and the
/// diagnostics collected so far (warnings included).
#[derive(Debug, Default)]
pub struct Session {
    /// Text of every file read, for rendering diagnostics.
    pub sources: SourceMap,
    /// Everything the stages reported, in order.
    pub diagnostics: Diagnostics,
    /// Every input file read (model, Inlines, semantics, lists), for depfiles and caches.
    pub inputs: Vec<PathBuf>,
}

impl Session {
    /// An empty session.
    pub fn new() -> Session {
        Session::default()
    }
}

/// Why a stage stopped.
#[derive(Debug)]
pub enum Failure {
    /// A file could not be read or written (exit code 2).
    Io(String),
    /// The input has errors; they are in [`Session::diagnostics`] (exit code 1).
    Invalid,
    /// The output could not be produced from valid input (exit code 1); the message says why.
    Output(String),
}

impl Failure {
    /// The process exit code for this failure.
    pub fn exit_code(&self) -> i32 {
        match self {
            Failure::Io(_) => 2,
            Failure::Invalid | Failure::Output(_) => 1,
        }
    }
}

/// Reads a scene (VRML97, OBJ, glTF) through the scene front end, recording the files read.
///
/// Warnings go to `session.diagnostics`; on [`Failure::Invalid`] the errors do too.
pub fn load_scene(session: &mut Session, path: &Path) -> Result<fdt_scene::Scene, Failure> {
    let scene = match fdt_scene::load::load(path, &mut session.sources) {
        Ok((scene, diags)) => {
            session.diagnostics.extend(diags);
            scene
        }
        Err(LoadError::Io { path, message }) => {
            return Err(Failure::Io(format!(
                "cannot read {}: {message}",
                path.display()
            )));
        }
        Err(LoadError::Invalid(diags)) => {
            session.diagnostics.extend(diags);
            return Err(Failure::Invalid);
        }
    };
    session.inputs.extend(scene.files_read.iter().cloned());
    if !session.inputs.iter().any(|p| p == path) {
        session.inputs.insert(0, path.to_path_buf());
    }
    Ok(scene)
}

/// Reads a model and its semantics and resolves them into a [`FaceModel`].
///
/// Warnings go to `session.diagnostics`; on [`Failure::Invalid`] the errors do too.
pub fn load_model(
    session: &mut Session,
    model: &Path,
    semantics: &Path,
) -> Result<FaceModel, Failure> {
    let scene = load_scene(session, model)?;
    let sem = match fdt_semantics::load_semantics(semantics, &mut session.sources) {
        Ok((sem, diags)) => {
            session.diagnostics.extend(diags);
            sem
        }
        Err(SemanticsError::Io { path, message }) => {
            return Err(Failure::Io(format!(
                "cannot read {}: {message}",
                path.display()
            )));
        }
        Err(SemanticsError::Invalid(diags)) => {
            session.diagnostics.extend(diags);
            return Err(Failure::Invalid);
        }
    };
    session.inputs.push(semantics.to_path_buf());
    if let Some(list) = &sem.feature_point_file {
        let base = semantics.parent().unwrap_or_else(|| Path::new(""));
        session.inputs.push(base.join(&list.value));
    }
    match fdt_semantics::resolve(scene, &sem, &session.sources) {
        Ok((model, diags)) => {
            session.diagnostics.extend(diags);
            Ok(model)
        }
        Err(diags) => {
            session.diagnostics.extend(diags);
            Err(Failure::Invalid)
        }
    }
}

/// Runs the modelers over every FAP of the model.
pub fn compile(model: &FaceModel, opts: &CompileOptions) -> Compiled {
    fdt_model::compile(model, opts)
}

/// The scene as the outputs write it: the input scene with the pivot Transforms the modelers
/// asked for inserted (eyeball and head rotations need a Transform whose `center` is the pivot).
///
/// Pivots that wrap the same nodes nest in list order, the first outermost; the geometry is
/// unchanged, since a Transform with only a `center` is the identity.
pub fn output_scene(model: &FaceModel, compiled: &Compiled) -> Result<fdt_scene::Scene, Failure> {
    let mut scene = model.scene.clone();
    fdt_model::pivot::insert_pivots(&mut scene, &compiled.added_pivots)
        .map_err(|e| Failure::Output(e.to_string()))?;
    Ok(scene)
}

/// The output model the writers take: the output scene, tables and feature points.
pub fn output_model<'a>(
    model: &'a FaceModel,
    scene: &'a fdt_scene::Scene,
    compiled: &'a Compiled,
) -> fdt_formats::OutputModel<'a> {
    let mut out = fdt_formats::OutputModel::new(model.name.clone(), scene, &compiled.tables);
    out.feature_points = model
        .feature_points
        .iter()
        .map(|(id, fp)| (id.to_string(), fp.position.to_array()))
        .collect();
    out
}

/// The vertex count of every mesh the tables move, for a `.fdt`'s `NVTX` section.
fn fdt_vertex_counts(model: &FaceModel, compiled: &Compiled) -> Vec<(String, u32)> {
    model
        .scene
        .meshes
        .iter()
        .enumerate()
        .map(|(i, m)| {
            (
                model.scene.mesh_label(fdt_scene::MeshId(i as u32)),
                m.positions.len() as u32,
            )
        })
        .filter(|(name, _)| {
            compiled
                .tables
                .tables
                .iter()
                .any(|t| t.meshes.iter().any(|m| &m.target == name))
        })
        .collect()
}

/// The pivots the modelers inserted, by name, for a `.fdt`'s `PIVT` section (a player of the
/// input scene inserts them). A pivot that wraps a node without a name cannot be listed.
fn fdt_pivots(model: &FaceModel, compiled: &Compiled) -> Vec<fdt_table::FdtPivot> {
    let scene = &model.scene;
    let name_of = |id: fdt_scene::NodeId| -> Option<String> {
        let i = id.0 as usize;
        match scene.nodes.get(i) {
            Some(n) => n.name.clone(),
            // Inserted pivots take the ids after the scene's nodes, in list order.
            None => compiled
                .added_pivots
                .get(i - scene.nodes.len())
                .map(|p| p.name.clone()),
        }
    };
    compiled
        .added_pivots
        .iter()
        .filter_map(|p| {
            Some(fdt_table::FdtPivot {
                name: p.name.clone(),
                center: p.center.to_array(),
                wraps: p.wraps.iter().map(|w| name_of(*w)).collect::<Option<_>>()?,
            })
        })
        .collect()
}

/// Streams the `.fdt` of a compiled model into `w` (see [`fdt_table::write_fdt_to`]).
fn write_fdt_to<W: std::io::Write + std::io::Seek>(
    model: &FaceModel,
    compiled: &Compiled,
    input_hash: [u8; 32],
    w: &mut W,
) -> Result<u64, fdt_table::FdtError> {
    let counts = fdt_vertex_counts(model, compiled);
    let counts: Vec<(&str, u32)> = counts.iter().map(|(n, c)| (n.as_str(), *c)).collect();
    let pivots = fdt_pivots(model, compiled);
    let meta = fdt_table::FdtMeta {
        input_hash,
        tool_version: TOOL_VERSION,
        model_name: &model.name,
        vertex_counts: &counts,
        pivots: &pivots,
    };
    fdt_table::write_fdt_to(&compiled.tables, &meta, w)
}

/// Writes a compiled model in `format` to `path` atomically ([`write_atomic`]) and returns
/// the size written. A `.fdt` is serialised straight into the file
/// ([`fdt_table::write_fdt_to`]), never held in memory whole: on a dense scan its bytes are as
/// large as the tables themselves.
pub fn write_output(
    model: &FaceModel,
    compiled: &Compiled,
    format: Format,
    path: &Path,
    input_hash: [u8; 32],
) -> Result<u64, Failure> {
    let io =
        |m: &dyn std::fmt::Display| Failure::Io(format!("cannot write {}: {m}", path.display()));
    if format != Format::Fdt {
        let bytes = render_output_with_hash(model, compiled, format, input_hash)?;
        write_atomic(path, &bytes).map_err(|e| io(&e))?;
        return Ok(bytes.len() as u64);
    }
    let mut size = 0;
    atomic::write_atomic_with(path, |f| {
        size = write_fdt_to(model, compiled, input_hash, f)?;
        Ok(())
    })
    .map_err(|e| match e {
        fdt_table::FdtError::Io(m) => io(&m),
        e => Failure::Output(e.to_string()),
    })?;
    Ok(size)
}

/// Serialises a compiled model in `format` (a `.fdt` gets an all-zero `input_hash`).
pub fn render_output(
    model: &FaceModel,
    compiled: &Compiled,
    format: Format,
) -> Result<Vec<u8>, Failure> {
    render_output_with_hash(model, compiled, format, [0; 32])
}

/// Serialises a compiled model in `format`; a `.fdt` carries `input_hash` in its header (the
/// build key of [`cache::build_key`], which incremental builds compare).
pub fn render_output_with_hash(
    model: &FaceModel,
    compiled: &Compiled,
    format: Format,
    input_hash: [u8; 32],
) -> Result<Vec<u8>, Failure> {
    let scene = output_scene(model, compiled)?;
    let out = output_model(model, &scene, compiled);
    let err = |e: &dyn std::fmt::Display| Failure::Output(e.to_string());
    match format {
        Format::Fdt => {
            let mut out = std::io::Cursor::new(Vec::new());
            write_fdt_to(model, compiled, input_hash, &mut out).map_err(|e| err(&e))?;
            Ok(out.into_inner())
        }
        Format::Wrl => fdt_formats::mpeg4_vrml::write(&out, fdt_formats::mpeg4_vrml::Flavour::Wrl)
            .map(String::into_bytes)
            .map_err(|e| err(&e)),
        Format::Bt => fdt_formats::mpeg4_vrml::write(&out, fdt_formats::mpeg4_vrml::Flavour::Bt)
            .map(String::into_bytes)
            .map_err(|e| err(&e)),
        Format::Vrml97 => {
            fdt_formats::mpeg4_vrml::write(&out, fdt_formats::mpeg4_vrml::Flavour::Vrml97)
                .map(String::into_bytes)
                .map_err(|e| err(&e))
        }
        Format::Json => Ok(fdt_formats::json::write(&out).into_bytes()),
        Format::Glb => fdt_formats::gltf_out::write_glb_model(&out).map_err(|e| err(&e)),
        Format::Gltf => fdt_formats::gltf_out::write_gltf_json_model(&out)
            .map(String::into_bytes)
            .map_err(|e| err(&e)),
    }
}
