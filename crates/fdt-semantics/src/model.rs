//! The resolved face model: what the modelers consume.
//!
//! A [`FaceModel`] is a scene plus everything the semantics file and the standard say about it,
//! already checked: which objects play which role, where every known feature point is (in world
//! coordinates), the face frame and the FAPU measured on the neutral face, and the FAP
//! implementation table with the model's overrides applied.

use crate::fap_impl::FapImplTable;
use fdt_scene::{MeshId, NodeId, Scene};
use glam::DVec3;
use std::collections::BTreeMap;
use std::fmt;

/// A feature point label such as `2.1` or `11.6`: group (2..=11) and index within the group.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FpId {
    /// The group, 2..=11.
    pub group: u8,
    /// The index within the group, from 1.
    pub index: u8,
}

impl FpId {
    /// A label from its two numbers (not checked against the standard).
    pub const fn new(group: u8, index: u8) -> FpId {
        FpId { group, index }
    }
}

impl fmt::Display for FpId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.group, self.index)
    }
}

impl std::str::FromStr for FpId {
    type Err = String;
    /// Parses `G.I`; the label must have exactly one dot and two decimal numbers.
    fn from_str(s: &str) -> Result<FpId, String> {
        let (g, i) = s
            .split_once('.')
            .ok_or_else(|| format!("`{s}` is not a feature point label like `2.1`"))?;
        let g: u8 = g
            .parse()
            .map_err(|_| format!("`{s}`: group `{g}` is not a number"))?;
        let i: u8 = i
            .parse()
            .map_err(|_| format!("`{s}`: index `{i}` is not a number"))?;
        Ok(FpId::new(g, i))
    }
}

/// The role an object of the scene plays in the face.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Role {
    /// The face skin (required).
    Skin,
    /// The left eyeball (the face's own left).
    LeftEye,
    /// The right eyeball.
    RightEye,
    /// The left pupil (scaled by FAP 29), when it is a separate object.
    LeftPupil,
    /// The right pupil (FAP 30).
    RightPupil,
    /// Upper teeth.
    UpperTeeth,
    /// Lower teeth.
    LowerTeeth,
    /// Tongue.
    Tongue,
    /// Mouth cavity.
    MouthCavity,
    /// Hair.
    Hair,
    /// Shoulders, clothes, anything below the head.
    Shoulders,
    /// A named extra role.
    Extra(String),
}

impl Role {
    /// The name used in `semantics.toml`.
    pub fn key(&self) -> &str {
        match self {
            Role::Skin => "skin",
            Role::LeftEye => "left_eye",
            Role::RightEye => "right_eye",
            Role::LeftPupil => "left_pupil",
            Role::RightPupil => "right_pupil",
            Role::UpperTeeth => "upper_teeth",
            Role::LowerTeeth => "lower_teeth",
            Role::Tongue => "tongue",
            Role::MouthCavity => "mouth_cavity",
            Role::Hair => "hair",
            Role::Shoulders => "shoulders",
            Role::Extra(s) => s,
        }
    }

    /// Every built-in role key, for suggestions.
    pub const BUILT_IN: &'static [&'static str] = &[
        "skin",
        "left_eye",
        "right_eye",
        "left_pupil",
        "right_pupil",
        "upper_teeth",
        "lower_teeth",
        "tongue",
        "mouth_cavity",
        "hair",
        "shoulders",
    ];

    /// The role for a key; unknown keys are extras.
    pub fn from_key(key: &str) -> Role {
        match key {
            "skin" => Role::Skin,
            "left_eye" => Role::LeftEye,
            "right_eye" => Role::RightEye,
            "left_pupil" => Role::LeftPupil,
            "right_pupil" => Role::RightPupil,
            "upper_teeth" => Role::UpperTeeth,
            "lower_teeth" => Role::LowerTeeth,
            "tongue" => Role::Tongue,
            "mouth_cavity" => Role::MouthCavity,
            "hair" => Role::Hair,
            "shoulders" => Role::Shoulders,
            other => Role::Extra(other.to_string()),
        }
    }
}

/// An object of the scene that plays a role: a named node and the meshes below it.
#[derive(Debug, Clone, PartialEq)]
pub struct RoleObject {
    /// The node named in the semantics file.
    pub node: NodeId,
    /// The name as written.
    pub name: String,
    /// The meshes at or below that node.
    pub meshes: Vec<MeshId>,
}

/// How a feature point is defined.
#[derive(Debug, Clone, PartialEq)]
pub enum FpSource {
    /// A vertex of a mesh.
    Vertex {
        /// The mesh.
        mesh: MeshId,
        /// Index into the mesh's positions.
        vertex: u32,
    },
    /// Explicit world coordinates (7.1 inside the neck, a pupil on a mesh without eyes).
    Point,
    /// The centroid of some vertices of a mesh.
    Centroid {
        /// The mesh.
        mesh: MeshId,
        /// The vertices averaged.
        vertices: Vec<u32>,
    },
}

/// A resolved feature point.
#[derive(Debug, Clone, PartialEq)]
pub struct FeaturePoint {
    /// Its label.
    pub id: FpId,
    /// World position in the neutral face.
    pub position: DVec3,
    /// How it was given.
    pub source: FpSource,
}

/// The face's own frame: +x the face's left, +y up, +z out of the face (design.md §3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaceFrame {
    /// Origin in world coordinates (the midpoint of the pupils when derived).
    pub origin: DVec3,
    /// Unit x axis in world coordinates.
    pub x: DVec3,
    /// Unit y axis.
    pub y: DVec3,
    /// Unit z axis.
    pub z: DVec3,
}

impl FaceFrame {
    /// The world frame itself (origin 0, axes the world's).
    pub const WORLD: FaceFrame = FaceFrame {
        origin: DVec3::ZERO,
        x: DVec3::X,
        y: DVec3::Y,
        z: DVec3::Z,
    };

    /// World point to face coordinates.
    pub fn to_face(&self, p: DVec3) -> DVec3 {
        let d = p - self.origin;
        DVec3::new(d.dot(self.x), d.dot(self.y), d.dot(self.z))
    }

    /// Face coordinates to a world point.
    pub fn from_face(&self, q: DVec3) -> DVec3 {
        self.origin + self.x * q.x + self.y * q.y + self.z * q.z
    }

    /// A face-frame direction to a world direction.
    pub fn dir_to_world(&self, v: DVec3) -> DVec3 {
        self.x * v.x + self.y * v.y + self.z * v.z
    }

    /// A world direction to face-frame components.
    pub fn dir_to_face(&self, v: DVec3) -> DVec3 {
        DVec3::new(v.dot(self.x), v.dot(self.y), v.dot(self.z))
    }
}

/// Facial animation parameter units, in world units per FAP unit (already divided by 1024).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fapu {
    /// IRISD = IRISD0 / 1024.
    pub irisd: f64,
    /// ES = ES0 / 1024.
    pub es: f64,
    /// ENS = ENS0 / 1024.
    pub ens: f64,
    /// MNS = MNS0 / 1024.
    pub mns: f64,
    /// MW = MW0 / 1024.
    pub mw: f64,
    /// AU = 1e-5 rad.
    pub au: f64,
}

/// The unit a FAP is measured in.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "UPPERCASE")]
pub enum FapuKind {
    /// Iris diameter.
    Irisd,
    /// Eye separation.
    Es,
    /// Eye–nose separation.
    Ens,
    /// Mouth–nose separation.
    Mns,
    /// Mouth width.
    Mw,
    /// Angle unit.
    Au,
}

impl Fapu {
    /// The size of one unit of this kind.
    pub fn get(&self, kind: FapuKind) -> f64 {
        match kind {
            FapuKind::Irisd => self.irisd,
            FapuKind::Es => self.es,
            FapuKind::Ens => self.ens,
            FapuKind::Mns => self.mns,
            FapuKind::Mw => self.mw,
            FapuKind::Au => self.au,
        }
    }
}

/// A scene with its semantics resolved: the input of the modelers.
#[derive(Debug, Clone)]
pub struct FaceModel {
    /// Model name from the semantics file.
    pub name: String,
    /// The scene.
    pub scene: Scene,
    /// Objects by role.
    pub roles: BTreeMap<Role, RoleObject>,
    /// Every feature point the model has.
    pub feature_points: BTreeMap<FpId, FeaturePoint>,
    /// Feature points the semantics file declares absent, with the reason given.
    pub absent_feature_points: BTreeMap<FpId, String>,
    /// The face frame.
    pub frame: FaceFrame,
    /// The FAPU.
    pub fapu: Fapu,
    /// The FAP implementation table, defaults with this model's overrides.
    pub fap_table: FapImplTable,
}

impl FaceModel {
    /// A feature point's world position.
    pub fn fp(&self, id: FpId) -> Option<DVec3> {
        self.feature_points.get(&id).map(|f| f.position)
    }

    /// The object playing a role.
    pub fn role(&self, role: &Role) -> Option<&RoleObject> {
        self.roles.get(role)
    }
}
