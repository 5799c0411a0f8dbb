//! A synthetic head for the rotation and transform tests, built in code: a skin height field
//! with eyelids lying on spheres around two eyeballs (each a UV sphere under a Transform, with
//! a pupil disc under its own Transform), a chin, an upper lip, lower teeth, a tongue and a
//! mouth cavity. Units are centimetres, the world frame is the face frame.

#![allow(dead_code)]

use fdt_scene::{Mesh, MeshId, Node, NodeId, NodeKind, Polygons, Scene, TransformFields};
use fdt_semantics::fap_impl::FapImplTable;
use fdt_semantics::{FaceFrame, FaceModel, Fapu, FeaturePoint, FpId, FpSource, Role, RoleObject};
use fdt_table::{FaceDefMesh, eval_mesh_table};
use glam::DVec3;
use std::collections::BTreeMap;

pub const EYE_R: f64 = 1.2;
pub const LID_R: f64 = 1.3;
pub const IRISD0: f64 = 1.1;
pub const ES0: f64 = 6.4;
pub const MNS0: f64 = 1.6;
pub const PUPIL_R: f64 = 0.2;

pub fn eye_centre(side: f64) -> DVec3 {
    DVec3::new(side * ES0 / 2.0, 0.0, -EYE_R)
}

pub fn add_node(
    scene: &mut Scene,
    name: Option<&str>,
    parent: Option<NodeId>,
    kind: NodeKind,
) -> NodeId {
    let id = NodeId(scene.nodes.len() as u32);
    scene.nodes.push(Node {
        name: name.map(str::to_string),
        parent,
        children: Vec::new(),
        kind,
        use_of: None,
        span: None,
    });
    match parent {
        Some(p) => scene.nodes[p.0 as usize].children.push(id),
        None => scene.roots.push(id),
    }
    id
}

pub fn add_shape(
    scene: &mut Scene,
    name: &str,
    parent: Option<NodeId>,
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
) -> (NodeId, MeshId) {
    let mid = MeshId(scene.meshes.len() as u32);
    let node = add_node(
        scene,
        Some(name),
        parent,
        NodeKind::Shape {
            mesh: Some(mid),
            appearance: Default::default(),
        },
    );
    let mut polygons = Polygons::default();
    for t in &triangles {
        polygons.push(t);
    }
    scene.meshes.push(Mesh {
        name: Some(format!("{name}_ifs")),
        node: Some(node),
        positions,
        polygons,
        triangle_polygon: (0..triangles.len() as u32).collect(),
        triangles,
        ccw: true,
        solid: false,
        convex: true,
        ..Mesh::default()
    });
    (node, mid)
}

/// A UV sphere at the origin.
pub fn uv_sphere(r: f64, rings: u32, segs: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut p = vec![DVec3::new(0.0, r, 0.0)];
    for i in 1..rings {
        let th = std::f64::consts::PI * f64::from(i) / f64::from(rings);
        for j in 0..segs {
            let ph = 2.0 * std::f64::consts::PI * f64::from(j) / f64::from(segs);
            p.push(DVec3::new(
                r * th.sin() * ph.cos(),
                r * th.cos(),
                r * th.sin() * ph.sin(),
            ));
        }
    }
    p.push(DVec3::new(0.0, -r, 0.0));
    let last = p.len() as u32 - 1;
    let mut t = Vec::new();
    let ring = |i: u32, j: u32| 1 + (i - 1) * segs + (j % segs);
    for j in 0..segs {
        t.push([0, ring(1, j + 1), ring(1, j)]);
        t.push([last, ring(rings - 1, j), ring(rings - 1, j + 1)]);
    }
    for i in 1..rings - 1 {
        for j in 0..segs {
            let (a, b, c, d) = (
                ring(i, j),
                ring(i, j + 1),
                ring(i + 1, j),
                ring(i + 1, j + 1),
            );
            t.push([a, b, d]);
            t.push([a, d, c]);
        }
    }
    (p, t)
}

/// A disc in the local xy plane facing +z.
pub fn disc(r: f64, segs: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut p = vec![DVec3::ZERO];
    for j in 0..segs {
        let a = 2.0 * std::f64::consts::PI * f64::from(j) / f64::from(segs);
        p.push(DVec3::new(r * a.cos(), r * a.sin(), 0.0));
    }
    let t = (0..segs).map(|j| [0, 1 + j, 1 + (j + 1) % segs]).collect();
    (p, t)
}

/// The skin's depth at (x, y): a gently curved face, the eyelids on spheres of radius LID_R
/// around the eyeball centres, lips bulging forward.
pub fn skin_z(x: f64, y: f64) -> f64 {
    let mut z = 0.4 - 0.03 * x * x - 0.004 * (y + 2.0) * (y + 2.0);
    for s in [1.0, -1.0] {
        let c = eye_centre(s);
        let d2 = (x - c.x).powi(2) + (y - c.y).powi(2);
        // An eye socket, and the lids on a sphere of radius LID_R around the eyeball.
        z -= 0.9 * (-d2 / 1.21).exp();
        if d2 < LID_R * LID_R {
            z = z.max(c.z + (LID_R * LID_R - d2).sqrt());
        }
    }
    // Lips around the mouth line y = -4.
    let lip = (-((x / 2.0).powi(2)) - ((y + 4.0) / 0.6).powi(2)).exp();
    z + 0.5 * lip
}

pub struct Head {
    pub model: FaceModel,
    pub skin: MeshId,
    pub eyes: [NodeId; 2],
    pub pupils: [NodeId; 2],
    pub teeth: MeshId,
    pub tongue: MeshId,
    pub cavity: MeshId,
}

/// The synthetic head. `eye_transforms`: eyes under Transforms centred on the eyeball (as an
/// exporter writes them); otherwise the eye meshes are in world coordinates under plain Shapes.
pub fn head(eye_transforms: bool) -> Head {
    let mut scene = Scene::default();
    // Skin: a grid over x in [-6, 6], y in [-9, 4].
    let (nx, ny) = (97u32, 105u32);
    let mut pos = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let x = -6.0 + 12.0 * f64::from(i) / f64::from(nx - 1);
            let y = -9.0 + 13.0 * f64::from(j) / f64::from(ny - 1);
            pos.push(DVec3::new(x, y, skin_z(x, y)));
        }
    }
    let mut tris = Vec::new();
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let a = j * nx + i;
            tris.push([a, a + 1, a + nx + 1]);
            tris.push([a, a + nx + 1, a + nx]);
        }
    }
    let skin_pos = pos.clone();
    let (skin_node, skin) = add_shape(&mut scene, "Skin", None, pos, tris);
    let mut eyes = [NodeId(0); 2];
    let mut pupils = [NodeId(0); 2];
    let mut eye_meshes = [Vec::new(), Vec::new()];
    let mut pupil_meshes = [Vec::new(), Vec::new()];
    for (k, s) in [1.0, -1.0].into_iter().enumerate() {
        let c = eye_centre(s);
        let name = if s > 0.0 { "LeftEye" } else { "RightEye" };
        let pname = if s > 0.0 { "LeftPupil" } else { "RightPupil" };
        let (sp, st) = uv_sphere(EYE_R, 24, 32);
        let (dp, dt) = disc(PUPIL_R, 16);
        if eye_transforms {
            let t = add_node(
                &mut scene,
                Some(name),
                None,
                NodeKind::Transform(TransformFields {
                    translation: c,
                    ..TransformFields::default()
                }),
            );
            let (_, em) = add_shape(&mut scene, &format!("{name}Ball"), Some(t), sp, st);
            let pt = add_node(
                &mut scene,
                Some(pname),
                Some(t),
                NodeKind::Transform(TransformFields {
                    translation: DVec3::new(0.0, 0.0, EYE_R + 0.001),
                    ..TransformFields::default()
                }),
            );
            let (_, pm) = add_shape(&mut scene, &format!("{pname}Disc"), Some(pt), dp, dt);
            eyes[k] = t;
            pupils[k] = pt;
            eye_meshes[k] = vec![em, pm];
            pupil_meshes[k] = vec![pm];
        } else {
            let (en, em) = add_shape(
                &mut scene,
                name,
                None,
                sp.into_iter().map(|p| p + c).collect(),
                st,
            );
            let (pn, pm) = add_shape(
                &mut scene,
                pname,
                None,
                dp.into_iter()
                    .map(|p| p + c + DVec3::new(0.0, 0.0, EYE_R + 0.001))
                    .collect(),
                dt,
            );
            eyes[k] = en;
            pupils[k] = pn;
            eye_meshes[k] = vec![em];
            pupil_meshes[k] = vec![pm];
        }
    }
    // Lower teeth: a row of boxes along an arc behind the lower lip, top at the mouth line.
    let mut tp = Vec::new();
    let mut tt = Vec::new();
    for i in 0..9 {
        let a = -0.9 + 0.225 * f64::from(i);
        let centre = DVec3::new(1.6 * a.sin(), -4.35, -0.3 - 1.6 * (1.0 - a.cos()));
        let base = tp.len() as u32;
        for dz in [-0.15, 0.15] {
            for dy in [-0.3, 0.3] {
                for dx in [-0.1, 0.1] {
                    tp.push(centre + DVec3::new(dx, dy, dz));
                }
            }
        }
        for f in [
            [0, 1, 3, 2],
            [4, 6, 7, 5],
            [0, 4, 5, 1],
            [2, 3, 7, 6],
            [0, 2, 6, 4],
            [1, 5, 7, 3],
        ] {
            tt.push([base + f[0], base + f[1], base + f[2]]);
            tt.push([base + f[0], base + f[2], base + f[3]]);
        }
    }
    let (teeth_node, teeth) = add_shape(&mut scene, "LowerTeeth", None, tp, tt);
    // Tongue: a flattened sphere behind the teeth.
    let (gp, gt) = uv_sphere(1.0, 10, 16);
    let gp = gp
        .into_iter()
        .map(|p| DVec3::new(p.x * 1.2, p.y * 0.35 - 4.6, p.z * 1.6 - 2.2))
        .collect();
    let (tongue_node, tongue) = add_shape(&mut scene, "Tongue", None, gp, gt);
    // Mouth cavity: a box shell from above the mouth line to below it.
    let (cp, ct) = uv_sphere(1.0, 12, 16);
    let cp = cp
        .into_iter()
        .map(|p| DVec3::new(p.x * 1.8, p.y * 1.2 - 4.0, p.z * 2.0 - 2.2))
        .collect();
    let (cavity_node, cavity) = add_shape(&mut scene, "MouthCavity", None, cp, ct);

    let mut roles = BTreeMap::new();
    let obj = |scene: &Scene, node: NodeId, name: &str| RoleObject {
        node,
        name: name.to_string(),
        meshes: scene.meshes_under(node),
    };
    roles.insert(Role::Skin, obj(&scene, skin_node, "Skin"));
    let en = ["LeftEye", "RightEye"];
    let pn = ["LeftPupil", "RightPupil"];
    for k in 0..2 {
        let (er, pr) = if k == 0 {
            (Role::LeftEye, Role::LeftPupil)
        } else {
            (Role::RightEye, Role::RightPupil)
        };
        roles.insert(er, obj(&scene, eyes[k], en[k]));
        roles.insert(pr, obj(&scene, pupils[k], pn[k]));
        let _ = (&eye_meshes, &pupil_meshes);
    }
    roles.insert(Role::LowerTeeth, obj(&scene, teeth_node, "LowerTeeth"));
    roles.insert(Role::Tongue, obj(&scene, tongue_node, "Tongue"));
    roles.insert(Role::MouthCavity, obj(&scene, cavity_node, "MouthCavity"));

    let mut fps = BTreeMap::new();
    let mut vertex_fp = |id: FpId, x: f64, y: f64| {
        let (i, p) = skin_pos
            .iter()
            .enumerate()
            .min_by(|a, b| {
                let da = (a.1.x - x).powi(2) + (a.1.y - y).powi(2);
                let db = (b.1.x - x).powi(2) + (b.1.y - y).powi(2);
                da.total_cmp(&db)
            })
            .unwrap();
        fps.insert(
            id,
            FeaturePoint {
                id,
                position: *p,
                source: FpSource::Vertex {
                    mesh: skin,
                    vertex: i as u32,
                },
            },
        );
    };
    let h = IRISD0 / 2.0;
    for (s, up, low, pupil, c1, c2) in [
        (1.0, (3, 1), (3, 3), (3, 5), (3, 7), (3, 11)),
        (-1.0, (3, 2), (3, 4), (3, 6), (3, 8), (3, 12)),
    ] {
        let c = eye_centre(s);
        vertex_fp(FpId::new(up.0, up.1), c.x, h);
        vertex_fp(FpId::new(low.0, low.1), c.x, -h);
        vertex_fp(FpId::new(pupil.0, pupil.1), c.x, 0.0);
        vertex_fp(FpId::new(c1.0, c1.1), c.x + s * 1.25, 0.0);
        vertex_fp(FpId::new(c2.0, c2.1), c.x - s * 1.25, 0.0);
    }
    vertex_fp(FpId::new(2, 1), 0.0, -8.0);
    vertex_fp(FpId::new(2, 2), 0.0, -4.0);
    vertex_fp(FpId::new(2, 3), 0.0, -4.0);
    vertex_fp(FpId::new(8, 1), 0.0, -3.6);
    let mut point = |id: FpId, p: DVec3| {
        fps.insert(
            id,
            FeaturePoint {
                id,
                position: p,
                source: FpSource::Point,
            },
        );
    };
    point(FpId::new(2, 13), DVec3::new(5.0, -3.0, -5.0));
    point(FpId::new(2, 14), DVec3::new(-5.0, -3.0, -5.0));
    point(FpId::new(7, 1), DVec3::new(0.0, -5.0, -6.0));

    let model = FaceModel {
        name: "synthetic".into(),
        scene,
        roles,
        feature_points: fps,
        absent_feature_points: BTreeMap::new(),
        frame: FaceFrame::WORLD,
        fapu: Fapu {
            irisd: IRISD0 / 1024.0,
            es: ES0 / 1024.0,
            ens: 2.5 / 1024.0,
            mns: MNS0 / 1024.0,
            mw: 4.0 / 1024.0,
            au: 1e-5,
        },
        fap_table: FapImplTable::standard(),
    };
    Head {
        model,
        skin,
        eyes,
        pupils,
        teeth,
        tongue,
        cavity,
    }
}

/// Offsets of every vertex of a mesh at amplitude `f` from the tables aimed at it.
pub fn offsets(tables: &[FaceDefMesh], target: &str, n: usize, f: f64) -> Vec<DVec3> {
    let mut out = vec![[0.0; 3]; n];
    for t in tables.iter().filter(|t| t.target == target) {
        eval_mesh_table(t, f, &mut out).expect("valid table");
    }
    out.into_iter().map(DVec3::from_array).collect()
}

/// Segment–triangle intersection (Möller–Trumbore), excluding the end points.
pub fn segment_hits_triangle(p: DVec3, q: DVec3, a: DVec3, b: DVec3, c: DVec3) -> bool {
    let d = q - p;
    let e1 = b - a;
    let e2 = c - a;
    let h = d.cross(e2);
    let det = e1.dot(h);
    if det.abs() < 1e-14 {
        return false;
    }
    let s = p - a;
    let u = s.dot(h) / det;
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let qv = s.cross(e1);
    let v = d.dot(qv) / det;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let t = e2.dot(qv) / det;
    t > 1e-9 && t < 1.0 - 1e-9
}

/// Unit normals of triangles.
pub fn normals(pos: &[DVec3], tris: &[[u32; 3]]) -> Vec<DVec3> {
    tris.iter()
        .map(|t| {
            let (a, b, c) = (pos[t[0] as usize], pos[t[1] as usize], pos[t[2] as usize]);
            (b - a).cross(c - a).normalize_or_zero()
        })
        .collect()
}
