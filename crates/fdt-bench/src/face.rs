//! The benchmark faces: the shipped MediaPipe face, subdivided to a target vertex count.
//!
//! The coarse face is read from the repository's `models/mediapipe-face/` with the project's
//! own OBJ front end and semantics loader, so the benchmarks run exactly what `fdt-build`
//! runs. Subdivision ([`crate::subdivide`]) keeps the 468 original vertex numbers, so the
//! shipped `semantics.toml` (which names feature points by vertex number) resolves unchanged on
//! every size; the feature points, face frame and FAPU are therefore the same at every size.

use crate::subdivide::{self, SubdivideError};
use fdt_diag::SourceMap;
use fdt_scene::{LoadError, Mesh, Polygons};
use fdt_semantics::{FaceModel, SemanticsError, SemanticsFile};
use std::path::{Path, PathBuf};

/// The sizes of the benchmarks: a label and a target vertex count.
pub const SIZES: [(&str, u64); 5] = [
    ("5k", 5_000),
    ("30k", 30_000),
    ("50k", 50_000),
    ("500k", 500_000),
    ("2M", 2_000_000),
];

/// The object (OBJ object, VRML DEF name) the semantics call the skin.
pub const SKIN: &str = "mediapipe-face";

/// Why a benchmark face could not be made.
#[derive(Debug, thiserror::Error)]
pub enum FaceError {
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// The shipped model or its semantics did not load (rendered diagnostics).
    #[error("the shipped MediaPipe face does not load:\n{0}")]
    Model(String),
    /// The subdivision failed.
    #[error(transparent)]
    Subdivide(#[from] SubdivideError),
}

/// The folder of the shipped MediaPipe face in this repository.
pub fn model_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/mediapipe-face")
}

/// The coarse face: its scene as the OBJ front end reads it and its parsed semantics.
#[derive(Debug)]
pub struct BaseFace {
    /// The scene of `mediapipe-face.obj`.
    pub scene: fdt_scene::Scene,
    /// The parsed `semantics.toml`.
    pub semantics: SemanticsFile,
    /// The text of `semantics.toml`, to copy next to generated model files.
    pub semantics_text: String,
    /// Sources of the two files (for diagnostics of a later resolve).
    pub sources: SourceMap,
}

impl BaseFace {
    /// Loads the shipped face from [`model_dir`].
    pub fn load() -> Result<BaseFace, FaceError> {
        let dir = model_dir();
        let mut sources = SourceMap::new();
        let obj = dir.join("mediapipe-face.obj");
        let scene = match fdt_scene::load::load(&obj, &mut sources) {
            Ok((scene, _warnings)) => scene,
            Err(LoadError::Io { path, message }) => return Err(FaceError::Io { path, message }),
            Err(LoadError::Invalid(d)) => return Err(FaceError::Model(sources.render_all(&d))),
        };
        let sem_path = dir.join("semantics.toml");
        let semantics_text = std::fs::read_to_string(&sem_path).map_err(|e| FaceError::Io {
            path: sem_path.clone(),
            message: e.to_string(),
        })?;
        let semantics = match fdt_semantics::load_semantics(&sem_path, &mut sources) {
            Ok((s, _warnings)) => s,
            Err(SemanticsError::Io { path, message }) => {
                return Err(FaceError::Io { path, message });
            }
            Err(SemanticsError::Invalid(d)) => {
                return Err(FaceError::Model(sources.render_all(&d)));
            }
        };
        Ok(BaseFace {
            scene,
            semantics,
            semantics_text,
            sources,
        })
    }

    /// The skin mesh of the coarse face.
    pub fn skin(&self) -> Result<&Mesh, FaceError> {
        single_mesh(&self.scene)
    }

    /// The segments per edge whose subdivision comes nearest to `target` vertices.
    pub fn segments_for(&self, target: u64) -> Result<u32, FaceError> {
        let m = self.skin()?;
        Ok(subdivide::segments_for(
            m.positions.len() as u64,
            subdivide::edges(&m.triangles).len() as u64,
            m.triangles.len() as u64,
            target,
        ))
    }

    /// The face with every triangle split into `k²`, resolved against the shipped semantics.
    ///
    /// The skin keeps its polygons-as-triangles; texture coordinates and normals are dropped
    /// (the writers would otherwise split vertices by corner and the sizes would not be the
    /// vertex counts).
    pub fn subdivided(&self, label: &str, k: u32) -> Result<BenchFace, FaceError> {
        let mut scene = self.scene.clone();
        let mesh = scene
            .meshes
            .first_mut()
            .ok_or_else(|| FaceError::Model("the scene has no mesh".into()))?;
        let s = subdivide::subdivide(&mesh.positions, &mesh.triangles, k)?;
        let mut polygons = Polygons::default();
        for t in &s.triangles {
            polygons.push(t);
        }
        mesh.triangle_polygon = (0..s.triangles.len() as u32).collect();
        mesh.positions = s.positions;
        mesh.triangles = s.triangles;
        mesh.polygons = polygons;
        mesh.tex_coords.clear();
        mesh.tex_coord_index = None;
        mesh.normals.clear();
        mesh.normal_index = None;
        let model = match fdt_semantics::resolve(scene, &self.semantics, &self.sources) {
            Ok((model, _warnings)) => model,
            Err(d) => return Err(FaceError::Model(self.sources.render_all(&d))),
        };
        Ok(BenchFace {
            label: label.to_string(),
            segments: k,
            model,
            semantics_text: self.semantics_text.clone(),
        })
    }

    /// The face subdivided to about `target` vertices ([`BaseFace::segments_for`]).
    pub fn near(&self, label: &str, target: u64) -> Result<BenchFace, FaceError> {
        self.subdivided(label, self.segments_for(target)?)
    }
}

fn single_mesh(scene: &fdt_scene::Scene) -> Result<&Mesh, FaceError> {
    match scene.meshes.as_slice() {
        [m] => Ok(m),
        other => Err(FaceError::Model(format!(
            "expected one mesh in the MediaPipe face, found {}",
            other.len()
        ))),
    }
}

/// One benchmark face: the subdivided MediaPipe face, resolved and ready to compile.
#[derive(Debug, Clone)]
pub struct BenchFace {
    /// The size label (`"50k"`).
    pub label: String,
    /// Segments per edge of the subdivision.
    pub segments: u32,
    /// The resolved model.
    pub model: FaceModel,
    /// The shipped semantics, to write next to the model files.
    pub semantics_text: String,
}

impl BenchFace {
    /// The skin mesh.
    pub fn skin(&self) -> Result<&Mesh, FaceError> {
        single_mesh(&self.model.scene)
    }

    /// Number of skin vertices.
    pub fn vertex_count(&self) -> usize {
        self.skin().map_or(0, |m| m.positions.len())
    }

    /// Number of skin triangles.
    pub fn triangle_count(&self) -> usize {
        self.skin().map_or(0, |m| m.triangles.len())
    }
}
