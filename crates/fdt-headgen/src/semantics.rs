//! Resolution of the feature points of a `semantics.toml` against a scene: the subset of the
//! project's schema the shipped models use (`[objects]`, `[feature_points]` given by vertex,
//! centroid or point, `[absent]`), with the completeness checks a shipped model must pass.
//!
//! The project's own loader is `fdt_semantics`; this module lets the pictures and the
//! generator's tests work on the models independently of it.

use crate::obj::ObjMesh;
use fdt_scene::{Appearance, GroupKind, Mesh, MeshId, Node, NodeId, NodeKind, Polygons, Scene};
use glam::DVec3;
use std::collections::BTreeMap;

/// A feature point label `group.index`, ordered numerically (2.2 before 2.10).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Fp(pub u8, pub u8);

impl std::fmt::Display for Fp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{}", self.0, self.1)
    }
}

impl std::str::FromStr for Fp {
    type Err = String;
    fn from_str(s: &str) -> Result<Fp, String> {
        let (g, i) = s
            .split_once('.')
            .ok_or_else(|| format!("`{s}` is not a feature point label like `2.1`"))?;
        match (g.parse(), i.parse()) {
            (Ok(g), Ok(i)) => Ok(Fp(g, i)),
            _ => Err(format!("`{s}` is not a feature point label like `2.1`")),
        }
    }
}

/// A resolved feature point.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedFp {
    /// World position.
    pub position: DVec3,
    /// The object named, if the point is on one.
    pub object: Option<String>,
    /// The vertex, when given by vertex.
    pub vertex: Option<u32>,
}

/// The semantics of a model as resolved against its scene.
#[derive(Debug, Clone, Default)]
pub struct Resolved {
    /// `[model] name`.
    pub name: String,
    /// Roles and the object names they refer to.
    pub roles: BTreeMap<String, String>,
    /// Every feature point given.
    pub points: BTreeMap<Fp, ResolvedFp>,
    /// Feature points declared absent, with the reason.
    pub absent: BTreeMap<Fp, String>,
}

/// The 84 standard feature points, read from `semantics/mpeg4/feature_points.toml` text.
pub fn standard_fps(feature_points_toml: &str) -> Result<Vec<Fp>, String> {
    let t: toml::Table = feature_points_toml.parse().map_err(|e| format!("{e}"))?;
    let list = t
        .get("fp")
        .and_then(|v| v.as_array())
        .ok_or("no [[fp]] entries")?;
    list.iter()
        .map(|e| {
            e.get("id")
                .and_then(|v| v.as_str())
                .ok_or_else(|| "an [[fp]] entry has no id".to_string())?
                .parse()
        })
        .collect()
}

/// The meshes of the object named `name`: the node with that name and the meshes below it,
/// else the mesh with that name.
pub fn object_meshes(scene: &Scene, name: &str) -> Vec<MeshId> {
    match scene.find_node(name) {
        Some(n) => scene.meshes_under(n),
        None => scene.find_mesh(name).into_iter().collect(),
    }
}

/// Resolves a semantics file against a scene. Errors (unknown object, vertex out of range, an
/// FP both given and absent, a label that is not standard, a standard FP neither given nor
/// declared absent) are returned as messages, all of them.
pub fn resolve(text: &str, scene: &Scene, standard: &[Fp]) -> Result<Resolved, Vec<String>> {
    let t: toml::Table = text.parse().map_err(|e| vec![format!("{e}")])?;
    let mut errors = Vec::new();
    let mut out = Resolved {
        name: t
            .get("model")
            .and_then(|m| m.get("name"))
            .and_then(|n| n.as_str())
            .unwrap_or_default()
            .to_string(),
        ..Resolved::default()
    };
    if out.name.is_empty() {
        errors.push("[model] name is missing".to_string());
    }
    if let Some(objs) = t.get("objects").and_then(|o| o.as_table()) {
        for (role, v) in objs {
            let entries: Vec<(String, &toml::Value)> = match v.as_table() {
                Some(extra) if role == "extra" => {
                    extra.iter().map(|(k, v)| (k.clone(), v)).collect()
                }
                _ => vec![(role.clone(), v)],
            };
            for (role, v) in entries {
                match v.as_str() {
                    Some(name) if !object_meshes(scene, name).is_empty() => {
                        out.roles.insert(role, name.to_string());
                    }
                    Some(name) => {
                        errors.push(format!("role {role}: no object `{name}` with a mesh"))
                    }
                    None => errors.push(format!("role {role}: expected an object name")),
                }
            }
        }
    }
    if !out.roles.contains_key("skin") {
        errors.push("[objects] skin is missing".to_string());
    }
    let mesh_of = |name: &str, errors: &mut Vec<String>, fp: &str| -> Option<MeshId> {
        let m = object_meshes(scene, name);
        match m.as_slice() {
            [one] => Some(*one),
            [] => {
                errors.push(format!("{fp}: no object `{name}`"));
                None
            }
            _ => {
                errors.push(format!(
                    "{fp}: object `{name}` has {} meshes; name one of them",
                    m.len()
                ));
                None
            }
        }
    };
    let vertex = |mesh: MeshId, v: i64, errors: &mut Vec<String>, fp: &str| -> Option<DVec3> {
        let pos = scene.world_positions(mesh);
        let p = usize::try_from(v).ok().and_then(|i| pos.get(i).copied());
        if p.is_none() {
            errors.push(format!(
                "{fp}: vertex {v} is outside the {} vertices",
                pos.len()
            ));
        }
        p
    };
    if let Some(fps) = t.get("feature_points").and_then(|o| o.as_table()) {
        for (label, v) in fps {
            let fp: Fp = match label.parse() {
                Ok(f) => f,
                Err(e) => {
                    errors.push(e);
                    continue;
                }
            };
            if !standard.contains(&fp) {
                errors.push(format!("{label} is not an MPEG-4 feature point"));
                continue;
            }
            let obj = v.get("object").and_then(|o| o.as_str());
            let r = if let Some(p) = v.get("point").and_then(|p| p.as_array()) {
                let c: Vec<f64> = p
                    .iter()
                    .filter_map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
                    .collect();
                if c.len() == 3 {
                    Some(ResolvedFp {
                        position: DVec3::new(c[0], c[1], c[2]),
                        object: None,
                        vertex: None,
                    })
                } else {
                    errors.push(format!("{label}: point needs 3 numbers"));
                    None
                }
            } else if let (Some(o), Some(vx)) = (obj, v.get("vertex").and_then(|x| x.as_integer()))
            {
                mesh_of(o, &mut errors, label)
                    .and_then(|m| vertex(m, vx, &mut errors, label))
                    .map(|p| ResolvedFp {
                        position: p,
                        object: Some(o.to_string()),
                        vertex: Some(vx as u32),
                    })
            } else if let (Some(o), Some(list)) =
                (obj, v.get("centroid").and_then(|x| x.as_array()))
            {
                mesh_of(o, &mut errors, label).and_then(|m| {
                    let ps: Option<Vec<DVec3>> = list
                        .iter()
                        .map(|x| {
                            x.as_integer()
                                .and_then(|i| vertex(m, i, &mut errors, label))
                        })
                        .collect();
                    ps.filter(|p| !p.is_empty()).map(|p| ResolvedFp {
                        position: p.iter().sum::<DVec3>() / p.len() as f64,
                        object: Some(o.to_string()),
                        vertex: None,
                    })
                })
            } else {
                errors.push(format!(
                    "{label}: give `point`, or `object` with `vertex` or `centroid`"
                ));
                None
            };
            if let Some(r) = r {
                out.points.insert(fp, r);
            }
        }
    }
    if let Some(abs) = t.get("absent").and_then(|o| o.as_table()) {
        for (label, why) in abs {
            match label.parse::<Fp>() {
                Ok(fp) if out.points.contains_key(&fp) => {
                    errors.push(format!("{label} is both given and declared absent"))
                }
                Ok(fp) => {
                    out.absent
                        .insert(fp, why.as_str().unwrap_or_default().to_string());
                }
                Err(e) => errors.push(e),
            }
        }
    }
    for fp in standard {
        if !out.points.contains_key(fp) && !out.absent.contains_key(fp) {
            errors.push(format!("{fp} is neither given nor declared absent"));
        }
    }
    if errors.is_empty() {
        Ok(out)
    } else {
        Err(errors)
    }
}

/// A scene holding an OBJ mesh as one object named `name` (an OBJ without `o`/`g` lines is
/// named after its file stem).
pub fn scene_from_obj(name: &str, obj: &ObjMesh) -> Scene {
    let mut polygons = Polygons::default();
    for t in &obj.triangles {
        polygons.push(t);
    }
    let mesh = Mesh {
        name: Some(name.to_string()),
        node: Some(NodeId(1)),
        positions: obj.positions.clone(),
        triangle_polygon: (0..obj.triangles.len() as u32).collect(),
        triangles: obj.triangles.clone(),
        polygons,
        tex_coords: obj.tex_coords.clone(),
        ccw: true,
        convex: true,
        ..Mesh::default()
    };
    Scene {
        nodes: vec![
            Node {
                name: None,
                parent: None,
                children: vec![NodeId(1)],
                kind: NodeKind::Group(GroupKind::Group),
                use_of: None,
                span: None,
            },
            Node {
                name: Some(name.to_string()),
                parent: Some(NodeId(0)),
                children: Vec::new(),
                kind: NodeKind::Shape {
                    mesh: Some(MeshId(0)),
                    appearance: Appearance::default(),
                },
                use_of: None,
                span: None,
            },
        ],
        roots: vec![NodeId(0)],
        meshes: vec![mesh],
        ..Scene::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri_scene() -> Scene {
        let obj = crate::obj::read_obj("v 0 0 0\nv 2 0 0\nv 0 2 0\nf 1 2 3\n").unwrap();
        scene_from_obj("tri", &obj)
    }

    #[test]
    fn labels_order_numerically() {
        let a: Fp = "2.2".parse().unwrap();
        let b: Fp = "2.10".parse().unwrap();
        assert!(a < b);
        assert!("2".parse::<Fp>().is_err());
    }

    #[test]
    fn resolves_vertex_centroid_and_point() {
        let std = vec![Fp(2, 1), Fp(2, 2), Fp(7, 1), Fp(6, 1)];
        let text = r#"
[model]
name = "t"
[objects]
skin = "tri"
[feature_points]
"2.1" = { object = "tri", vertex = 1 }
"2.2" = { object = "tri", centroid = [0, 1, 2] }
"7.1" = { point = [1, 2, 3.5] }
[absent]
"6.1" = "no tongue"
"#;
        let r = resolve(text, &tri_scene(), &std).unwrap();
        assert_eq!(r.points[&Fp(2, 1)].position, DVec3::new(2.0, 0.0, 0.0));
        assert!(
            (r.points[&Fp(2, 2)].position - DVec3::new(2.0 / 3.0, 2.0 / 3.0, 0.0)).length() < 1e-12
        );
        assert_eq!(r.points[&Fp(7, 1)].position, DVec3::new(1.0, 2.0, 3.5));
        assert_eq!(r.absent[&Fp(6, 1)], "no tongue");
    }

    #[test]
    fn reports_every_problem() {
        let std = vec![Fp(2, 1), Fp(2, 2), Fp(2, 3)];
        let text = r#"
[model]
name = "t"
[objects]
skin = "nothing"
[feature_points]
"2.1" = { object = "tri", vertex = 7 }
"2.2" = { object = "tri", vertex = 0 }
"12.1" = { point = [0, 0, 0] }
[absent]
"2.2" = "x"
"#;
        let e = resolve(text, &tri_scene(), &std).unwrap_err();
        let all = e.join("\n");
        assert!(all.contains("no object `nothing`"), "{all}");
        assert!(all.contains("vertex 7 is outside"), "{all}");
        assert!(all.contains("12.1 is not an MPEG-4"), "{all}");
        assert!(all.contains("2.2 is both"), "{all}");
        assert!(all.contains("2.3 is neither"), "{all}");
    }
}
