//! Builds the reference head from the MediaPipe face: the skin with an open mouth, eye
//! openings and a closed back of the head, and the generated objects placed from the face's
//! own landmarks.

use crate::obj::ObjMesh;
use crate::scene::{HeadScene, Item, Material, Shape, TriMesh};
use crate::shapes::{
    Arch, ArchLandmarks, TongueLandmarks, TongueSpec, back_half_ellipsoid, loft, sphere_band,
    superellipse_ring, teeth_arch, tongue, uv_sphere,
};
use crate::topology::{
    INNER_LIP_LOWER, INNER_LIP_UPPER, LEFT_EYE_LOWER, LEFT_EYE_UPPER, OUTER_LIP_LOWER,
    OUTER_LIP_UPPER, RIGHT_EYE_LOWER, RIGHT_EYE_UPPER, check_contours, edge_map, has_directed_edge,
    triangles_inside,
};
use crate::vrml::snap;
use glam::{DVec2, DVec3};
use std::collections::BTreeSet;

/// Number of vertices of the MediaPipe face; the skin keeps them first, in order.
pub const FACE_VERTICES: usize = 468;

/// Eyeball radius (cm): large enough that the eyeball's front silhouette covers the whole
/// eye opening, corners included, so no gap shows between lid and eye.
pub const EYE_RADIUS: f64 = 1.35;
/// Clearance between the eyeball and the lid margin vertex closest to it (cm).
pub const LID_CLEARANCE: f64 = 0.01;
/// Iris radius (cm).
pub const IRIS_RADIUS: f64 = 0.55;
/// Depth of the inner roll of each lip, into the mouth (cm).
pub const LIP_ROLL_DEPTH: f64 = 0.35;
/// How far behind the lip seam the incisors stand (cm).
pub const TEETH_BEHIND_SEAM: f64 = 0.5;
/// The top of the spine, FP 7.1 (world coordinates, cm): on the midline, below the level of
/// the ear region of the face border and behind the jaw angle, inside the neck.
pub const TOP_OF_SPINE: DVec3 = DVec3::new(0.0, -2.0, -4.0);

/// The back of the head: an ellipsoid the face border blends into.
const SKULL_CENTER: DVec3 = DVec3::new(0.0, 0.5, -2.0);
const SKULL_RADII: DVec3 = DVec3::new(8.0, 10.5, 10.0);

const SKIN: DVec3 = DVec3::new(0.87, 0.68, 0.56);
const LIPS: DVec3 = DVec3::new(0.72, 0.38, 0.38);
const BROWS: DVec3 = DVec3::new(0.42, 0.3, 0.22);
const HAIR: DVec3 = DVec3::new(0.3, 0.2, 0.13);
const SOCKET: DVec3 = DVec3::new(0.78, 0.5, 0.47);

/// Brow band of the MediaPipe face (upper and lower rows, both sides).
const BROW_VERTICES: [u32; 20] = [
    336, 296, 334, 293, 300, 285, 295, 282, 283, 276, 107, 66, 105, 63, 70, 55, 65, 52, 53, 46,
];

/// Vertex numbers of the generated objects' feature points, and the pivots.
#[derive(Debug, Clone, PartialEq)]
pub struct Landmarks {
    /// Eyeball centres (left = +x, right).
    pub eye_centers: [DVec3; 2],
    /// Pupil centres: vertex 0 of `LeftPupilMesh` / `RightPupilMesh`.
    pub pupil_centers: [DVec3; 2],
    /// Upper teeth: 9.8 (top) and 9.10 (bottom).
    pub upper_teeth: ArchLandmarks,
    /// Lower teeth: 9.11 (top) and 9.9 (bottom).
    pub lower_teeth: ArchLandmarks,
    /// Tongue: 6.1–6.4.
    pub tongue: TongueLandmarks,
    /// First skin vertex after the face's own (the lip rolls, sockets and back of the head).
    pub first_new_skin_vertex: u32,
}

/// The generated head and where its landmarks are.
#[derive(Debug, Clone)]
pub struct Head {
    /// The scene to write.
    pub scene: HeadScene,
    /// Landmark vertices and pivots.
    pub landmarks: Landmarks,
}

/// Builds the reference head from the MediaPipe canonical face.
///
/// Fails with a message when the mesh does not have the MediaPipe topology (its contours are
/// checked) or is not mirror-symmetric about x = 0.
pub fn build_head(face: &ObjMesh) -> Result<Head, String> {
    if face.positions.len() < FACE_VERTICES {
        return Err(format!(
            "the face has {} vertices; the MediaPipe canonical face has {FACE_VERTICES}",
            face.positions.len()
        ));
    }
    if face.tex_coords.len() != face.positions.len() {
        return Err(format!(
            "the face has {} texture coordinates for {} vertices",
            face.tex_coords.len(),
            face.positions.len()
        ));
    }
    let n = face.positions.len() as u32;
    if let Some(t) = face.triangles.iter().find(|t| t.iter().any(|&v| v >= n)) {
        return Err(format!("triangle {t:?} refers to a vertex the face lacks"));
    }
    check_contours(&face.positions, &face.triangles, 1e-4)?;
    let mut skin = SkinBuilder::new(face);
    let eyes = [
        eyeball_center(&face.positions, &LEFT_EYE_UPPER, &LEFT_EYE_LOWER)?,
        eyeball_center(&face.positions, &RIGHT_EYE_UPPER, &RIGHT_EYE_LOWER)?,
    ];
    skin.open_mouth();
    skin.open_eye(&LEFT_EYE_UPPER, &LEFT_EYE_LOWER, eyes[0]);
    skin.open_eye(&RIGHT_EYE_UPPER, &RIGHT_EYE_LOWER, eyes[1]);
    skin.close_back_of_head();
    let first_new = FACE_VERTICES as u32;
    let seam_mid = skin.mesh.positions[13];
    let skin_mesh = skin.finish();

    let (left_eye, left_pupil) = eye_item("Left", eyes[0]);
    let (right_eye, right_pupil) = eye_item("Right", eyes[1]);

    // Teeth: touching at the lip seam's height (neutral face), incisors just behind the seam.
    let seam_y = seam_mid.y;
    let front_z = seam_mid.z - TEETH_BEHIND_SEAM;
    let arch = |top_y: f64, bottom_y: f64| Arch {
        width: 2.05,
        depth: 2.6,
        front_z,
        top_y,
        bottom_y,
        thickness: 0.38,
        max_angle: 1.65,
        segments: 24,
    };
    let (upper, upper_lm) = teeth_arch(&arch(seam_y + 0.95, seam_y + 0.01));
    let (lower, lower_lm) = teeth_arch(&arch(seam_y - 0.01, seam_y - 0.9));

    // Tongue: flat on the floor of the mouth, its tip against the teeth's inner face at the
    // seam height (neutral face).
    let tip_z = front_z - 0.38 - 0.06;
    let spec = TongueSpec {
        center_z: tip_z - 1.6,
        length: 1.6,
        width: 1.35,
        center_y: seam_y - 0.75,
        height: 0.55,
        under: 0.25,
        lift: 0.7,
        rings: 11,
        segments: 16,
    };
    let (tongue_mesh, tongue_lm) = tongue(&spec);

    let cavity = back_half_ellipsoid(
        DVec3::new(0.0, seam_y, front_z - 0.9),
        DVec3::new(2.8, 2.3, 3.8),
        8,
        24,
    );

    let shape = |def: &str, material: Material, mesh: TriMesh| {
        Item::Shape(Shape {
            def: def.to_string(),
            geometry_def: format!("{def}Mesh"),
            material,
            mesh,
        })
    };
    let head = Item::Transform {
        def: "Head".into(),
        center: TOP_OF_SPINE,
        children: vec![
            shape("Face", Material::matte(SKIN.x, SKIN.y, SKIN.z), skin_mesh),
            left_eye,
            right_eye,
            shape("UpperTeeth", Material::glossy(0.95, 0.93, 0.84), upper),
            shape("LowerTeeth", Material::glossy(0.95, 0.93, 0.84), lower),
            shape("Tongue", Material::matte(0.8, 0.4, 0.42), tongue_mesh),
            shape("MouthCavity", Material::matte(0.36, 0.08, 0.09), cavity),
        ],
    };
    let shoulders = shoulders(&shape);

    let scene = HeadScene {
        comments: vec![
            "fdt-build reference head, generated by fdt-headgen from models/mediapipe-face/mediapipe-face.obj.".into(),
            "Do not edit: regenerate with".into(),
            "  cargo run -p fdt-headgen -- models/mediapipe-face/mediapipe-face.obj -o models/reference-head/reference-head.wrl".into(),
            String::new(),
            "Units cm; +x is the face's own left, +y up, +z out of the face (the MPEG-4 face frame).".into(),
            "Face: the MediaPipe canonical face mesh (Apache-2.0, see LICENSE); its 468 vertices keep".into(),
            "their numbers, new skin vertices follow them. Feature points: semantics.toml.".into(),
        ],
        title: "fdt-build reference head".into(),
        info: vec![
            "Made from the MediaPipe canonical face mesh, Copyright The MediaPipe Authors, Apache License 2.0".into(),
            "Generated by fdt-headgen; MPEG-4 feature points in semantics.toml".into(),
        ],
        viewpoints: vec![
            ("Front".into(), DVec3::new(0.0, -1.0, 60.0), DVec3::Z, 0.0),
            (
                "Right side".into(),
                DVec3::new(-60.0, -1.0, 0.0),
                DVec3::Y,
                -std::f64::consts::FRAC_PI_2,
            ),
        ],
        roots: vec![head, shoulders],
    };
    let landmarks = Landmarks {
        eye_centers: eyes,
        pupil_centers: [left_pupil, right_pupil],
        upper_teeth: upper_lm,
        lower_teeth: lower_lm,
        tongue: tongue_lm,
        first_new_skin_vertex: first_new,
    };
    Ok(Head { scene, landmarks })
}

/// The eyeball centre under one eye opening: x and y midway between the lid midpoints (the
/// centre of the opening), z as far forward as it can be while every lid-margin vertex stays at
/// least [`EYE_RADIUS`] + [`LID_CLEARANCE`] from it: the lids rest on the eyeball.
pub fn eyeball_center(p: &[DVec3], upper: &[u32], lower: &[u32]) -> Result<DVec3, String> {
    let mid = upper.len() / 2;
    let (a, b) = (p[upper[mid] as usize], p[lower[mid] as usize]);
    let (cx, cy) = (0.5 * (a.x + b.x), 0.5 * (a.y + b.y));
    let r = EYE_RADIUS + LID_CLEARANCE;
    let mut cz = f64::INFINITY;
    for &v in upper.iter().chain(lower) {
        let q = p[v as usize];
        let dxy2 = (q.x - cx).powi(2) + (q.y - cy).powi(2);
        if dxy2 >= EYE_RADIUS * EYE_RADIUS {
            return Err(format!(
                "lid vertex {v} lies outside the eyeball's silhouette (radius {EYE_RADIUS} cm): \
                 the eye opening is too wide for the eyeball"
            ));
        }
        cz = cz.min(q.z - (r * r - dxy2).sqrt());
    }
    Ok(snap(DVec3::new(cx, cy, cz)))
}

/// One eye: `DEF <side>Eye Transform { center <eyeball centre> }` with the eyeball, the iris
/// and `DEF <side>Pupil Transform { center <pupil centre> }` holding the pupil (vertex 0 of
/// `<side>PupilMesh` is the pupil centre, FP 3.5/3.6). Returns the item and the pupil centre.
fn eye_item(side: &str, c: DVec3) -> (Item, DVec3) {
    let ri = EYE_RADIUS + 0.004;
    let rp = EYE_RADIUS + 0.008;
    let pupil_r = IRIS_RADIUS / 3.0;
    let ai = (IRIS_RADIUS / ri).asin();
    let ap = (pupil_r / rp).asin();
    let ball = uv_sphere(c, EYE_RADIUS, 16, 32);
    let iris = sphere_band(c, ri, ap * (rp / ri), ai, 3, 32);
    let pupil = sphere_band(c, rp, 0.0, ap, 2, 32);
    let pupil_center = pupil.positions[0];
    let s = |def: String, geometry_def: String, m: Material, mesh: TriMesh| {
        Item::Shape(Shape {
            def,
            geometry_def,
            material: m,
            mesh,
        })
    };
    let item = Item::Transform {
        def: format!("{side}Eye"),
        center: c,
        children: vec![
            s(
                format!("{side}Eyeball"),
                format!("{side}EyeballMesh"),
                Material::glossy(0.95, 0.95, 0.92),
                ball,
            ),
            s(
                format!("{side}Iris"),
                format!("{side}IrisMesh"),
                Material::glossy(0.28, 0.42, 0.55),
                iris,
            ),
            Item::Transform {
                def: format!("{side}Pupil"),
                center: pupil_center,
                children: vec![s(
                    format!("{side}PupilShape"),
                    format!("{side}PupilMesh"),
                    Material::glossy(0.02, 0.02, 0.02),
                    pupil,
                )],
            },
        ],
    };
    (item, pupil_center)
}

/// Neck, shirt collar and jacket under `DEF Shoulders Group`.
fn shoulders(shape: &dyn Fn(&str, Material, TriMesh) -> Item) -> Item {
    let (cz, seg) = (-4.0, 32);
    // Neck: from inside the head (the top of the spine is inside it) down into the jacket;
    // its front stays behind the mouth cavity, so it never shows through an open mouth.
    let neck_rings: Vec<Vec<DVec3>> = [-1.0, -6.0, -10.0, -13.0, -16.0]
        .iter()
        .map(|&y| superellipse_ring(0.0, cz, y, 5.0, 4.0, 2.0, seg))
        .collect();
    let neck = loft(&neck_rings, Some(DVec3::new(0.0, -1.0, cz)), None, |p| {
        DVec3::new(0.0, p.y, cz)
    });
    // Collar: a short cone around the base of the neck.
    let collar_rings: Vec<Vec<DVec3>> = [(-12.0, 5.25, 4.25), (-14.5, 5.9, 4.9), (-16.0, 6.4, 5.4)]
        .iter()
        .map(|&(y, rx, rz)| superellipse_ring(0.0, cz, y, rx, rz, 2.0, seg))
        .collect();
    let collar = loft(&collar_rings, None, None, |p| DVec3::new(0.0, p.y, cz));
    // Jacket: from the collar out over the shoulders and down, closed at the bottom.
    let jacket_rings: Vec<Vec<DVec3>> = [
        (-14.0, 6.2, 6.0, 2.0),
        (-15.0, 11.0, 7.0, 2.6),
        (-16.5, 15.5, 8.0, 3.2),
        (-19.0, 18.0, 8.6, 3.6),
        (-23.0, 19.0, 9.0, 3.8),
        (-30.0, 19.0, 9.0, 3.8),
    ]
    .iter()
    .map(|&(y, rx, rz, e)| superellipse_ring(0.0, cz, y, rx, rz, e, seg))
    .collect();
    let jacket = loft(&jacket_rings, None, Some(DVec3::new(0.0, -30.0, cz)), |p| {
        DVec3::new(0.0, p.y.max(-29.0), cz)
    });
    Item::Group {
        def: "Shoulders".into(),
        children: vec![
            shape("Neck", Material::matte(SKIN.x, SKIN.y, SKIN.z), neck),
            shape("Shirt", Material::matte(0.93, 0.93, 0.9), collar),
            shape("Jacket", Material::matte(0.18, 0.22, 0.32), jacket),
        ],
    }
}

/// The skin under construction: the face's vertices first, new ones appended.
struct SkinBuilder {
    mesh: TriMesh,
    tex: Vec<DVec2>,
    colors: Vec<DVec3>,
    removed: BTreeSet<usize>,
}

impl SkinBuilder {
    fn new(face: &ObjMesh) -> SkinBuilder {
        let positions: Vec<DVec3> = face.positions.iter().copied().map(snap).collect();
        let n = positions.len();
        let mut colors = vec![SKIN; n];
        for &v in &BROW_VERTICES {
            colors[v as usize] = BROWS;
        }
        for v in lip_region(&face.triangles) {
            colors[v as usize] = LIPS;
        }
        SkinBuilder {
            mesh: TriMesh {
                positions,
                triangles: face.triangles.clone(),
                tex_coords: None,
                colors: None,
                crease_angle: 1.4,
            },
            tex: face.tex_coords.clone(),
            colors,
            removed: BTreeSet::new(),
        }
    }

    /// Appends a vertex copying texture coordinate of `like`; returns its index.
    fn add(&mut self, p: DVec3, like: u32, color: DVec3) -> u32 {
        self.mesh.positions.push(snap(p));
        self.tex.push(self.tex[like as usize]);
        self.colors.push(color);
        (self.mesh.positions.len() - 1) as u32
    }

    /// Adds the strip of quads between `chain` (existing vertices) and `inner`, oriented like
    /// the kept skin triangle on the other side of each chain edge.
    fn strip(&mut self, chain: &[u32], inner: &[u32]) {
        let edges = edge_map(&self.mesh.triangles);
        for k in 0..chain.len() - 1 {
            let (a, b) = (chain[k], chain[k + 1]);
            let (ia, ib) = (inner[k], inner[k + 1]);
            let skin_runs_ab = edges
                .get(&(a.min(b), a.max(b)))
                .into_iter()
                .flatten()
                .filter(|&&t| !self.removed.contains(&t))
                .any(|&t| has_directed_edge(&self.mesh.triangles[t], a, b));
            let quad = if skin_runs_ab {
                [[b, a, ia], [b, ia, ib]]
            } else {
                [[a, b, ib], [a, ib, ia]]
            };
            for t in quad {
                if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                    self.mesh.triangles.push(t);
                }
            }
        }
    }

    /// Opens the mouth: drops the triangles between the inner-lip contours, brings each pair of
    /// facing contour vertices together on one seam (lips in contact, upper and lower vertices
    /// distinct, corners shared) and gives each lip a roll into the mouth.
    fn open_mouth(&mut self) {
        let inside = triangles_inside(&self.mesh.triangles, &INNER_LIP_UPPER, &INNER_LIP_LOWER);
        self.removed.extend(inside);
        let n = INNER_LIP_UPPER.len();
        for k in 1..n - 1 {
            let (u, l) = (INNER_LIP_UPPER[k] as usize, INNER_LIP_LOWER[k] as usize);
            let m = snap(0.5 * (self.mesh.positions[u] + self.mesh.positions[l]));
            self.mesh.positions[u] = m;
            self.mesh.positions[l] = m;
        }
        let back = DVec3::new(0.0, 0.0, -LIP_ROLL_DEPTH);
        let corner = |s: &mut SkinBuilder, v: u32| {
            let p = s.mesh.positions[v as usize] + back;
            s.add(p, v, LIPS)
        };
        let c0 = corner(self, INNER_LIP_UPPER[0]);
        let c1 = corner(self, INNER_LIP_UPPER[n - 1]);
        for (chain, dy) in [(&INNER_LIP_UPPER, 0.12), (&INNER_LIP_LOWER, -0.12)] {
            let mut inner = vec![c0];
            for &v in &chain[1..n - 1] {
                let p = self.mesh.positions[v as usize] + back + DVec3::new(0.0, dy, 0.0);
                inner.push(self.add(p, v, LIPS));
            }
            inner.push(c1);
            self.strip(&chain[..], &inner);
        }
    }

    /// Opens one eye: drops the triangles inside the lid margins and lines the opening with a
    /// strip from the margin into the eyeball (radius `EYE_RADIUS − 0.12` around `c`).
    fn open_eye(&mut self, upper: &[u32], lower: &[u32], c: DVec3) {
        self.removed
            .extend(triangles_inside(&self.mesh.triangles, upper, lower));
        let mut corners: Option<(u32, u32)> = None;
        for chain in [upper, lower] {
            let last = chain.len() - 1;
            let inner: Vec<u32> = chain
                .iter()
                .enumerate()
                .map(|(k, &v)| match corners {
                    // Both lids share the corner vertices of the lining, as they share the
                    // corners of the margin.
                    Some((a, _)) if k == 0 => a,
                    Some((_, b)) if k == last => b,
                    _ => {
                        let p = self.mesh.positions[v as usize];
                        let q = c + (p - c).normalize() * (EYE_RADIUS - 0.12);
                        self.add(q, v, SOCKET)
                    }
                })
                .collect();
            corners = Some((inner[0], inner[last]));
            self.strip(chain, &inner);
        }
    }

    /// Closes the head behind the face: rings from the face border to the back of a skull
    /// ellipsoid, each border vertex's column sliding along the ellipsoid towards its back pole.
    fn close_back_of_head(&mut self) {
        let border = border_loop(&self.mesh.triangles, &self.removed);
        let Some(&first) = border.first() else {
            return; // a closed face needs no back
        };
        let k_rings = 9;
        let mut columns: Vec<Vec<u32>> = Vec::new();
        for &b in &border {
            let p = self.mesh.positions[b as usize];
            let q = (p - SKULL_CENTER) / SKULL_RADII;
            let rho = q.length();
            let d = q / rho;
            let mut col = vec![b];
            for k in 1..k_rings {
                let s = k as f64 / k_rings as f64;
                let dir = slerp(d, -DVec3::Z, s);
                let w = s * s * (3.0 - 2.0 * s);
                let r = rho + (1.0 - rho) * w;
                let pt = SKULL_CENTER + SKULL_RADII * dir * r;
                let hair = smoothstep(-1.5, 2.5, pt.y);
                let color = SKIN.lerp(HAIR, hair);
                col.push(self.add(pt, b, color));
            }
            columns.push(col);
        }
        let pole = self.add(SKULL_CENTER - DVec3::Z * SKULL_RADII.z, first, HAIR);
        let m = columns.len();
        let mut tris = Vec::new();
        for j in 0..m {
            let (a, b) = (&columns[j], &columns[(j + 1) % m]);
            for k in 0..k_rings - 1 {
                tris.push([a[k], b[k], b[k + 1]]);
                tris.push([a[k], b[k + 1], a[k + 1]]);
            }
            tris.push([a[k_rings - 1], b[k_rings - 1], pole]);
        }
        crate::shapes::orient_outward(&self.mesh.positions, &mut tris, |_| SKULL_CENTER);
        self.mesh.triangles.extend(tris);
        // The border's own colour follows the hair where the hairline is.
        for &b in &border {
            let y = self.mesh.positions[b as usize].y;
            let hair = smoothstep(-1.5, 2.5, y) * 0.5;
            self.colors[b as usize] = SKIN.lerp(HAIR, hair);
        }
    }

    fn finish(mut self) -> TriMesh {
        let kept: Vec<[u32; 3]> = self
            .mesh
            .triangles
            .iter()
            .enumerate()
            .filter(|(i, _)| !self.removed.contains(i))
            .map(|(_, t)| *t)
            .collect();
        self.mesh.triangles = kept;
        self.mesh.tex_coords = Some(
            self.tex
                .iter()
                .map(|t| DVec2::new(round(t.x), round(t.y)))
                .collect(),
        );
        self.mesh.colors = Some(
            self.colors
                .iter()
                .map(|c| DVec3::new(round4(c.x), round4(c.y), round4(c.z)))
                .collect(),
        );
        self.mesh
    }
}

fn round(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

fn round4(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}

fn smoothstep(a: f64, b: f64, x: f64) -> f64 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Spherical interpolation between unit vectors (not antipodal).
fn slerp(a: DVec3, b: DVec3, t: f64) -> DVec3 {
    let cos = a.dot(b).clamp(-1.0, 1.0);
    let th = cos.acos();
    if th < 1e-9 {
        return a;
    }
    let s = th.sin();
    (a * ((1.0 - t) * th).sin() + b * (t * th).sin()) / s
}

/// The vertices enclosed by the outer lip contour (the contour included).
fn lip_region(triangles: &[[u32; 3]]) -> BTreeSet<u32> {
    let outer: BTreeSet<u32> = OUTER_LIP_UPPER
        .iter()
        .chain(&OUTER_LIP_LOWER)
        .copied()
        .collect();
    let edges = edge_map(triangles);
    let mut region: BTreeSet<u32> = INNER_LIP_UPPER
        .iter()
        .chain(&INNER_LIP_LOWER)
        .copied()
        .collect();
    let mut frontier: Vec<u32> = region.iter().copied().collect();
    while let Some(v) = frontier.pop() {
        if outer.contains(&v) {
            continue;
        }
        for &(a, b) in edges.keys() {
            let w = if a == v {
                b
            } else if b == v {
                a
            } else {
                continue;
            };
            if region.insert(w) {
                frontier.push(w);
            }
        }
    }
    region.extend(outer);
    region
}

/// The outer border of the kept skin triangles (edges used once that are not on an opening),
/// as a closed loop in the direction the triangles run it, starting at its lowest vertex number.
fn border_loop(triangles: &[[u32; 3]], removed: &BTreeSet<usize>) -> Vec<u32> {
    let kept: Vec<[u32; 3]> = triangles
        .iter()
        .enumerate()
        .filter(|(i, t)| !removed.contains(i) && t.iter().all(|&v| (v as usize) < FACE_VERTICES))
        .map(|(_, t)| *t)
        .collect();
    let openings: BTreeSet<u32> = INNER_LIP_UPPER
        .iter()
        .chain(&INNER_LIP_LOWER)
        .chain(&LEFT_EYE_UPPER)
        .chain(&LEFT_EYE_LOWER)
        .chain(&RIGHT_EYE_UPPER)
        .chain(&RIGHT_EYE_LOWER)
        .copied()
        .collect();
    // Directed border edges a→b of the kept triangles (the border runs with the triangles).
    let edges = edge_map(&kept);
    let mut next = std::collections::BTreeMap::new();
    for (&(a, b), ts) in &edges {
        if ts.len() != 1 || (openings.contains(&a) && openings.contains(&b)) {
            continue;
        }
        let t = kept[ts[0]];
        if has_directed_edge(&t, a, b) {
            next.insert(a, b);
        } else {
            next.insert(b, a);
        }
    }
    let Some(&start) = next.keys().next() else {
        return Vec::new();
    };
    let mut lp = vec![start];
    while let Some(&n) = next.get(lp.last().unwrap_or(&start)) {
        if n == start || lp.len() > next.len() {
            break;
        }
        lp.push(n);
    }
    lp
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eyeball_sits_behind_a_ring_of_lids() {
        // Lid margin: a ring of radius 1 in the plane z = 5 around (2, 3).
        let mut p = Vec::new();
        for k in 0..8 {
            let a = std::f64::consts::TAU * k as f64 / 8.0;
            p.push(DVec3::new(2.0 + a.cos(), 3.0 + a.sin(), 5.0));
        }
        let upper = [0u32, 1, 2, 3, 4];
        let lower = [0u32, 7, 6, 5, 4];
        let c = eyeball_center(&p, &upper, &lower).unwrap();
        let r = EYE_RADIUS + LID_CLEARANCE;
        assert!((c.x - 2.0).abs() < 1e-9 && (c.y - 3.0).abs() < 1e-9);
        assert!((c.z - (5.0 - (r * r - 1.0).sqrt())).abs() < 1e-6);
        for q in &p {
            assert!(q.distance(c) >= r - 1e-6);
        }
    }

    #[test]
    fn too_wide_an_opening_is_refused() {
        let p = vec![
            DVec3::new(-2.0, 0.0, 0.0),
            DVec3::new(0.0, 0.1, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(0.0, -0.1, 0.0),
        ];
        let e = eyeball_center(&p, &[0, 1, 2], &[0, 3, 2]).unwrap_err();
        assert!(e.contains("too wide"), "{e}");
    }

    #[test]
    fn slerp_ends_and_stays_unit() {
        let (a, b) = (DVec3::X, -DVec3::Z);
        assert!((slerp(a, b, 0.0) - a).length() < 1e-12);
        assert!((slerp(a, b, 1.0) - b).length() < 1e-12);
        assert!((slerp(a, b, 0.3).length() - 1.0).abs() < 1e-12);
        assert_eq!(smoothstep(0.0, 1.0, -1.0), 0.0);
        assert_eq!(smoothstep(0.0, 1.0, 0.5), 0.5);
    }
}
