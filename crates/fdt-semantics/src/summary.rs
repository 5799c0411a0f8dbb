//! The summary `fdt-build check` prints after the diagnostics: objects, feature points, face
//! frame, FAPU and which FAPs the model can support.
//!
//! [`CheckSummary`] serialises to JSON (`--format json`) and renders as text with `Display`.

use crate::fapu::{MEASURED, measure, neutral_name};
use crate::frame;
use crate::model::{FaceModel, FpSource};
use crate::standard::{fapu_name, standard};
pub use crate::support::{FapSupport, fap_support};
use fdt_diag::Diagnostics;
use std::collections::BTreeMap;
use std::fmt;

/// Everything `fdt-build check` reports about a resolved model.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CheckSummary {
    /// The model's name.
    pub model: String,
    /// Number of errors among the diagnostics.
    pub errors: usize,
    /// Number of warnings.
    pub warnings: usize,
    /// The objects by role.
    pub objects: Vec<ObjectSummary>,
    /// Feature points found, absent and missing.
    pub feature_points: FeaturePointSummary,
    /// The face frame.
    pub frame: FrameSummary,
    /// The five measured FAPU.
    pub fapu: Vec<FapuSummary>,
    /// The angle unit in radians.
    pub au: f64,
    /// Every FAP, 1..=68, supported or not, with the reason.
    pub faps: Vec<FapSupport>,
    /// How many FAPs are supported.
    pub supported_faps: usize,
}

/// One object playing a role.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ObjectSummary {
    /// The role key (`skin`, `left_eye`, …, or the extra role's name).
    pub role: String,
    /// The scene object's name.
    pub object: String,
    /// Its meshes.
    pub meshes: Vec<MeshSummary>,
    /// Vertices of all its meshes.
    pub vertices: usize,
    /// Triangles of all its meshes.
    pub triangles: usize,
}

/// One mesh of an object.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MeshSummary {
    /// Its display name.
    pub name: String,
    /// Number of vertices.
    pub vertices: usize,
    /// Number of triangles.
    pub triangles: usize,
}

/// The feature points of the model.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FeaturePointSummary {
    /// Points the model has, ascending.
    pub found: Vec<FoundFp>,
    /// Points declared absent, with the reason.
    pub absent: Vec<AbsentSummary>,
    /// Points of the standard neither given nor declared absent.
    pub missing: Vec<String>,
}

/// One feature point found.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FoundFp {
    /// The label.
    pub id: String,
    /// World position.
    pub position: [f64; 3],
    /// Position in the face frame.
    pub face: [f64; 3],
    /// How it is given (`vertex 152 of face`, `centroid of 3 vertices of LeftEye`, `point`).
    pub source: String,
}

/// One absent feature point.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AbsentSummary {
    /// The label.
    pub id: String,
    /// Why.
    pub reason: String,
}

/// The face frame in world coordinates.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FrameSummary {
    /// Origin.
    pub origin: [f64; 3],
    /// The face's left.
    pub x: [f64; 3],
    /// Up.
    pub y: [f64; 3],
    /// Out of the face.
    pub z: [f64; 3],
}

/// One measured FAPU.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FapuSummary {
    /// The neutral distance's name (`ES0`).
    pub name: String,
    /// The unit's name (`ES`).
    pub unit: String,
    /// The neutral distance used, in model units.
    pub neutral: f64,
    /// The unit: `neutral / 1024`.
    pub value: f64,
    /// What the feature points measure (`None` when they cannot be measured).
    pub measured: Option<f64>,
    /// `measured`, `semantics file` or `estimated`.
    pub source: String,
}

/// The summary of a resolved model and the diagnostics of its build.
pub fn summary(model: &FaceModel, diags: &Diagnostics) -> CheckSummary {
    let scene = &model.scene;
    let objects = model
        .roles
        .iter()
        .map(|(role, obj)| {
            let meshes: Vec<MeshSummary> = obj
                .meshes
                .iter()
                .map(|&m| {
                    let mesh = scene.mesh(m);
                    MeshSummary {
                        name: scene.mesh_label(m),
                        vertices: mesh.positions.len(),
                        triangles: mesh.triangles.len(),
                    }
                })
                .collect();
            ObjectSummary {
                role: role.key().to_string(),
                object: obj.name.clone(),
                vertices: meshes.iter().map(|m| m.vertices).sum(),
                triangles: meshes.iter().map(|m| m.triangles).sum(),
                meshes,
            }
        })
        .collect();
    let found = model
        .feature_points
        .values()
        .map(|fp| FoundFp {
            id: fp.id.to_string(),
            position: fp.position.to_array(),
            face: model.frame.to_face(fp.position).to_array(),
            source: match &fp.source {
                FpSource::Vertex { mesh, vertex } => {
                    format!("vertex {vertex} of {}", scene.mesh_label(*mesh))
                }
                FpSource::Centroid { mesh, vertices } => format!(
                    "centroid of {} vertices of {}",
                    vertices.len(),
                    scene.mesh_label(*mesh)
                ),
                FpSource::Point => "point".to_string(),
            },
        })
        .collect();
    let absent = model
        .absent_feature_points
        .iter()
        .map(|(id, reason)| AbsentSummary {
            id: id.to_string(),
            reason: reason.clone(),
        })
        .collect();
    let missing = standard()
        .feature_points
        .keys()
        .filter(|id| {
            !model.feature_points.contains_key(id) && !model.absent_feature_points.contains_key(id)
        })
        .map(|id| id.to_string())
        .collect();

    let positions: BTreeMap<_, _> = model
        .feature_points
        .iter()
        .map(|(k, v)| (*k, v.position))
        .collect();
    let (left, right) = frame::pupils(&positions, &model.roles, scene);
    let fapu = MEASURED
        .iter()
        .map(|&kind| {
            let name = neutral_name(kind);
            let value = model.fapu.get(kind);
            let neutral = value * 1024.0;
            let measured = measure(kind, &positions, left, right, &model.frame).ok();
            let estimated = diags.iter().any(|d| {
                d.code.as_deref() == Some("semantics::fapu-estimated") && d.message.contains(name)
            });
            let source = if estimated {
                "estimated"
            } else if measured.is_some_and(|m| (m - neutral).abs() <= 1e-9 * neutral.abs().max(1.0))
            {
                "measured"
            } else {
                "semantics file"
            };
            FapuSummary {
                name: name.to_string(),
                unit: fapu_name(kind).to_string(),
                neutral,
                value,
                measured,
                source: source.to_string(),
            }
        })
        .collect();
    let faps = fap_support(model);
    let f = &model.frame;
    CheckSummary {
        model: model.name.clone(),
        errors: diags.error_count(),
        warnings: diags.warning_count(),
        objects,
        feature_points: FeaturePointSummary {
            found,
            absent,
            missing,
        },
        frame: FrameSummary {
            origin: f.origin.to_array(),
            x: f.x.to_array(),
            y: f.y.to_array(),
            z: f.z.to_array(),
        },
        fapu,
        au: model.fapu.au,
        supported_faps: faps.iter().filter(|s| s.supported).count(),
        faps,
    }
}

/// A number with at most `digits` decimals, without trailing zeros (and no `-0`).
fn num(x: f64, digits: usize) -> String {
    let s = format!("{x:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".to_string() } else { s }
}

fn vec3(v: [f64; 3]) -> String {
    format!("({}, {}, {})", num(v[0], 4), num(v[1], 4), num(v[2], 4))
}

impl fmt::Display for CheckSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "model `{}`: {} error{}, {} warning{}",
            self.model,
            self.errors,
            if self.errors == 1 { "" } else { "s" },
            self.warnings,
            if self.warnings == 1 { "" } else { "s" }
        )?;
        writeln!(f, "\nobjects:")?;
        let rw = self.objects.iter().map(|o| o.role.len()).max().unwrap_or(0);
        let ow = self
            .objects
            .iter()
            .map(|o| o.object.len())
            .max()
            .unwrap_or(0);
        for o in &self.objects {
            writeln!(
                f,
                "  {:rw$}  {:ow$}  {:>7} vertices  {:>7} triangles{}",
                o.role,
                o.object,
                o.vertices,
                o.triangles,
                if o.meshes.len() > 1 {
                    format!("  ({} meshes)", o.meshes.len())
                } else {
                    String::new()
                }
            )?;
        }
        let fp = &self.feature_points;
        writeln!(
            f,
            "\nfeature points: {} given, {} absent, {} missing (of {})",
            fp.found.len(),
            fp.absent.len(),
            fp.missing.len(),
            fp.found.len() + fp.absent.len() + fp.missing.len()
        )?;
        if !fp.missing.is_empty() {
            writeln!(f, "  missing: {}", fp.missing.join(" "))?;
        }
        for a in &fp.absent {
            writeln!(f, "  absent:  {:5} {}", a.id, a.reason)?;
        }
        writeln!(f, "\nface frame (world coordinates):")?;
        writeln!(f, "  origin {}", vec3(self.frame.origin))?;
        writeln!(f, "  x (left) {}", vec3(self.frame.x))?;
        writeln!(f, "  y (up) {}", vec3(self.frame.y))?;
        writeln!(f, "  z (forward) {}", vec3(self.frame.z))?;
        writeln!(f, "\nFAPU (model units):")?;
        for u in &self.fapu {
            let measured = match (u.source.as_str(), u.measured) {
                ("measured", _) => String::new(),
                (_, Some(m)) => format!(", measured {}", num(m, 4)),
                (_, None) => ", not measurable".to_string(),
            };
            writeln!(
                f,
                "  {:6} = {:>9}  {:5} = {:>11}  ({}{measured})",
                u.name,
                num(u.neutral, 4),
                u.unit,
                num(u.value, 8),
                u.source
            )?;
        }
        writeln!(f, "  AU     = {} rad", self.au)?;
        writeln!(
            f,
            "\nFAPs: {} of {} supported",
            self.supported_faps,
            self.faps.len()
        )?;
        let nw = self.faps.iter().map(|s| s.name.len()).max().unwrap_or(0);
        for s in &self.faps {
            writeln!(
                f,
                "  {:>2} {:nw$}  {}  {}",
                s.number,
                s.name,
                if s.supported { "yes" } else { "no " },
                s.reason
            )?;
        }
        Ok(())
    }
}
