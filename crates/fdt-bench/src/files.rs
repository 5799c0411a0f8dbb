//! The benchmark face as input files: Wavefront OBJ and VRML97, plus its `semantics.toml`.
//!
//! Coordinates are written with six decimals, as the shipped MediaPipe OBJ has them, so the
//! file sizes are those of a real exported mesh of that many vertices. The skin object is
//! named [`SKIN`] in both formats (an OBJ `o` line, a VRML `DEF` on the Shape), which is the
//! name the shipped semantics give the skin.

use crate::face::{BenchFace, FaceError, SKIN};
use fdt_scene::Mesh;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The OBJ text of a mesh: `o name`, one `v` line per vertex, one `f` line per polygon.
///
/// ```
/// let mut mesh = fdt_scene::Mesh::default();
/// mesh.positions = vec![glam::DVec3::ZERO, glam::DVec3::X, glam::DVec3::Y];
/// mesh.polygons.push(&[0, 1, 2]);
/// let text = fdt_bench::files::obj_text(&mesh, "face");
/// assert!(text.starts_with("o face\nv 0.000000 0.000000 0.000000\n"));
/// assert!(text.ends_with("f 1 2 3\n"));
/// ```
pub fn obj_text(mesh: &Mesh, name: &str) -> String {
    let mut s = String::with_capacity(mesh.positions.len() * 36 + mesh.polygons.len() * 24);
    let _ = writeln!(s, "o {name}");
    for p in &mesh.positions {
        let _ = writeln!(s, "v {:.6} {:.6} {:.6}", p.x, p.y, p.z);
    }
    for poly in mesh.polygons.iter() {
        s.push('f');
        for &i in poly {
            let _ = write!(s, " {}", u64::from(i) + 1);
        }
        s.push('\n');
    }
    s
}

/// The VRML97 text of a mesh: one `DEF name Shape` with an IndexedFaceSet.
///
/// ```
/// let mut mesh = fdt_scene::Mesh::default();
/// mesh.positions = vec![glam::DVec3::ZERO, glam::DVec3::X, glam::DVec3::Y];
/// mesh.polygons.push(&[0, 1, 2]);
/// let text = fdt_bench::files::vrml_text(&mesh, "face");
/// assert!(text.starts_with("#VRML V2.0 utf8\n"));
/// assert!(text.contains("DEF face Shape") && text.contains("0 1 2 -1"));
/// ```
pub fn vrml_text(mesh: &Mesh, name: &str) -> String {
    let mut s = String::with_capacity(mesh.positions.len() * 36 + mesh.polygons.len() * 24);
    s.push_str("#VRML V2.0 utf8\n");
    let _ = writeln!(s, "DEF {name} Shape {{");
    s.push_str("  appearance Appearance { material Material { } }\n");
    s.push_str("  geometry IndexedFaceSet {\n    coord Coordinate { point [\n");
    for p in &mesh.positions {
        let _ = writeln!(s, "      {:.6} {:.6} {:.6},", p.x, p.y, p.z);
    }
    s.push_str("    ] }\n    coordIndex [\n");
    for poly in mesh.polygons.iter() {
        s.push_str("     ");
        for &i in poly {
            let _ = write!(s, " {i}");
        }
        s.push_str(" -1,\n");
    }
    s.push_str("    ]\n  }\n}\n");
    s
}

/// The files of one benchmark face in a folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FaceFiles {
    /// `mediapipe-face-{label}.obj`.
    pub obj: PathBuf,
    /// `mediapipe-face-{label}.wrl`.
    pub wrl: PathBuf,
    /// `semantics.toml` (the shipped one, unchanged).
    pub semantics: PathBuf,
}

impl BenchFace {
    /// The skin as OBJ text.
    pub fn obj_text(&self) -> Result<String, FaceError> {
        Ok(obj_text(self.skin()?, SKIN))
    }

    /// The skin as VRML97 text.
    pub fn vrml_text(&self) -> Result<String, FaceError> {
        Ok(vrml_text(self.skin()?, SKIN))
    }

    /// Writes the OBJ, the VRML and the semantics into `dir` (which must exist).
    pub fn write_files(&self, dir: &Path) -> Result<FaceFiles, FaceError> {
        let files = FaceFiles {
            obj: dir.join(format!("{SKIN}-{}.obj", self.label)),
            wrl: dir.join(format!("{SKIN}-{}.wrl", self.label)),
            semantics: dir.join("semantics.toml"),
        };
        let write = |path: &Path, text: &str| {
            std::fs::write(path, text).map_err(|e| FaceError::Io {
                path: path.to_path_buf(),
                message: e.to_string(),
            })
        };
        write(&files.obj, &self.obj_text()?)?;
        write(&files.wrl, &self.vrml_text()?)?;
        write(&files.semantics, &self.semantics_text)?;
        Ok(files)
    }
}
