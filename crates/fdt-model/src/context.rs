//! The shared modelling context: the face model with every mesh's world geometry, face-frame
//! coordinates, topology and surface, computed once and shared by all FAPs (read-only, `Sync`).

use crate::opening::Openings;
use crate::surface::Surface;
use crate::topology::Topology;
use fdt_scene::MeshId;
use fdt_semantics::fap_impl::FapImpl;
use fdt_semantics::{FaceFrame, FaceModel, Fapu, FpId, FpSource, Role};
use glam::{DMat3, DMat4, DVec3};
use std::collections::BTreeSet;
use std::sync::OnceLock;

/// One mesh of the scene as the modelers see it.
#[derive(Debug)]
pub struct MeshGeom {
    /// The mesh.
    pub id: MeshId,
    /// The name FaceDefMesh tables use for it ([`fdt_scene::Scene::mesh_label`]).
    pub target: String,
    /// Local to world.
    pub world_matrix: DMat4,
    /// World directions to local directions: the inverse of the world matrix's linear part.
    pub world_to_local: DMat3,
    /// Neutral world positions.
    pub world: Vec<DVec3>,
    /// Neutral positions in face coordinates (x left, y up, z out of the face).
    pub face: Vec<DVec3>,
    /// Triangles (indices checked against `world`; bad triangles dropped).
    pub triangles: Vec<[u32; 3]>,
    topology: OnceLock<Topology>,
    surface: OnceLock<Surface>,
}

impl MeshGeom {
    /// Vertex adjacency (built on first use).
    pub fn topology(&self) -> &Topology {
        self.topology
            .get_or_init(|| Topology::new(&self.world, &self.triangles))
    }

    /// The neutral surface in face coordinates with its BVH (built on first use).
    pub fn surface(&self) -> &Surface {
        self.surface
            .get_or_init(|| Surface::new(&self.face, &self.triangles))
    }

    /// A world displacement in this mesh's local coordinates.
    pub fn to_local(&self, world_displacement: DVec3) -> DVec3 {
        self.world_to_local * world_displacement
    }
}

/// Everything the modelers share: the model, its meshes' geometry, the face frame and the FAPU.
#[derive(Debug)]
pub struct Context<'a> {
    /// The face model.
    pub model: &'a FaceModel,
    /// The face frame.
    pub frame: FaceFrame,
    /// The FAPU.
    pub fapu: Fapu,
    /// Every mesh, indexed by `MeshId.0`.
    pub meshes: Vec<MeshGeom>,
    /// Each mesh's openings ([`crate::opening`]), worked out on first use: every FAP's fold
    /// guard needs them, and they depend on the mesh only.
    openings: Vec<OnceLock<Openings>>,
}

impl<'a> Context<'a> {
    /// Prepares the geometry of every mesh of the model's scene.
    pub fn new(model: &'a FaceModel) -> Context<'a> {
        let scene = &model.scene;
        let meshes: Vec<MeshGeom> = (0..scene.meshes.len())
            .map(|i| {
                let id = MeshId(i as u32);
                let mesh = scene.mesh(id);
                let world_matrix = scene.mesh_world_matrix(id);
                let lin = DMat3::from_mat4(world_matrix);
                let world_to_local = if lin.determinant().abs() > 1e-300 {
                    lin.inverse()
                } else {
                    DMat3::IDENTITY
                };
                let world: Vec<DVec3> = mesh
                    .positions
                    .iter()
                    .map(|p| world_matrix.transform_point3(*p))
                    .collect();
                let face = world.iter().map(|p| model.frame.to_face(*p)).collect();
                let n = world.len() as u32;
                let triangles = mesh
                    .triangles
                    .iter()
                    .copied()
                    .filter(|t| {
                        t.iter().all(|&v| v < n) && t[0] != t[1] && t[1] != t[2] && t[0] != t[2]
                    })
                    .collect();
                MeshGeom {
                    id,
                    target: scene.mesh_label(id),
                    world_matrix,
                    world_to_local,
                    world,
                    face,
                    triangles,
                    topology: OnceLock::new(),
                    surface: OnceLock::new(),
                }
            })
            .collect();
        let openings = meshes.iter().map(|_| OnceLock::new()).collect();
        Context {
            model,
            frame: model.frame,
            fapu: model.fapu,
            meshes,
            openings,
        }
    }

    /// The geometry of one mesh.
    pub fn mesh(&self, id: MeshId) -> Option<&MeshGeom> {
        self.meshes.get(id.0 as usize)
    }

    /// The triangles of `mesh` that close an opening of the face
    /// ([`crate::metrics::face_openings`]), computed once per mesh.
    pub fn openings(&self, mesh: MeshId) -> &BTreeSet<u32> {
        &self.openings_of(mesh).triangles
    }

    /// The triangles of `mesh` the fold guards leave out: the strips that close an opening
    /// ([`Openings::strips`]).
    pub fn guard_openings(&self, mesh: MeshId) -> &BTreeSet<u32> {
        &self.openings_of(mesh).strips
    }

    /// The openings of `mesh`: the triangles that close them and the sheet vertices that
    /// follow their contours ([`crate::opening`]), computed once per mesh.
    pub fn openings_of(&self, mesh: MeshId) -> &Openings {
        static NONE: Openings = Openings {
            triangles: BTreeSet::new(),
            strips: BTreeSet::new(),
            membrane: Vec::new(),
        };
        match self.openings.get(mesh.0 as usize) {
            Some(cell) => cell.get_or_init(|| crate::opening::of_face(self, mesh)),
            None => &NONE,
        }
    }

    /// The meshes of the object playing a role (by its key: `skin`, `left_eye`, …).
    pub fn role_meshes(&self, role_key: &str) -> Vec<MeshId> {
        self.model
            .role(&Role::from_key(role_key))
            .map(|o| o.meshes.clone())
            .unwrap_or_default()
    }

    /// A feature point's world position.
    pub fn fp(&self, id: FpId) -> Option<DVec3> {
        self.model.fp(id)
    }

    /// A feature point in face coordinates.
    pub fn fp_face(&self, id: FpId) -> Option<DVec3> {
        self.model.fp(id).map(|p| self.frame.to_face(p))
    }

    /// The vertex a feature point is, on one of `meshes`: its own vertex when it is given as a
    /// vertex of one of them, else the vertex of those meshes nearest to it.
    pub fn fp_vertex(&self, id: FpId, meshes: &[MeshId]) -> Option<(MeshId, u32)> {
        let fp = self.model.feature_points.get(&id)?;
        if let FpSource::Vertex { mesh, vertex } = fp.source
            && meshes.contains(&mesh)
            && self
                .mesh(mesh)
                .is_some_and(|g| (vertex as usize) < g.world.len())
        {
            return Some((mesh, vertex));
        }
        let mut best: Option<(f64, MeshId, u32)> = None;
        for &m in meshes {
            let Some(g) = self.mesh(m) else { continue };
            for (i, p) in g.world.iter().enumerate() {
                let d = p.distance_squared(fp.position);
                if best.is_none_or(|(bd, _, _)| d < bd) {
                    best = Some((d, m, i as u32));
                }
            }
        }
        best.map(|(_, m, v)| (m, v))
    }

    /// The size of one unit of a FAP's entry, in world units.
    pub fn unit(&self, entry: &FapImpl) -> f64 {
        self.fapu.get(entry.fapu)
    }

    /// The positive direction of a FAP entry in world coordinates (unit).
    pub fn direction_world(&self, entry: &FapImpl) -> DVec3 {
        let [x, y, z] = entry.direction();
        self.frame.dir_to_world(DVec3::new(x, y, z))
    }

    /// A length that sets the scale of the face (the eye separation ES0, else the bounding box).
    pub fn face_scale(&self) -> f64 {
        let es0 = self.fapu.es * 1024.0;
        if es0.is_finite() && es0 > 0.0 {
            return es0;
        }
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for g in &self.meshes {
            for p in &g.world {
                lo = lo.min(*p);
                hi = hi.max(*p);
            }
        }
        let d = (hi - lo).length();
        if d.is_finite() && d > 0.0 { d } else { 1.0 }
    }
}
