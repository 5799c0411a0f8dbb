//! Resolving a semantics file against a scene: the [`FaceModel`].
//!
//! Resolution checks what the schema alone cannot: that every named object exists in the scene,
//! that vertex indices are within their mesh, that no two feature points sit on the same vertex;
//! it computes each feature point's world position, the face frame, the FAPU, and the FAP
//! implementation table with the model's overrides.

use crate::fap_impl::{FapImplTable, apply_lip_contour, apply_override};
use crate::fapu::{
    MEASURED, Plausibility, estimate_irisd0, eyelid_openings, measure, neutral_name, plausibility,
};
use crate::frame::{self, FrameError, PupilSource};
use crate::model::*;
use crate::placement::{allowed_on, home_roles, home_words};
use crate::schema::{FpSpec, Located, SemanticsFile, SrcSpan};
use crate::standard::standard;
use crate::suggest::nearest;
use fdt_diag::{Diagnostic, Diagnostics, SourceMap};
use fdt_scene::{MeshId, NodeId, Scene};
use glam::DVec3;
use std::collections::{BTreeMap, BTreeSet};

/// Resolves `sem` against `scene` into a [`FaceModel`].
///
/// On success the warnings are returned with the model; `Err` carries every diagnostic, at
/// least one an error. `sources` holds the files the spans point into (the diagnostics are
/// rendered with it).
///
/// ```
/// use fdt_diag::SourceMap;
/// use fdt_scene::{Mesh, Node, NodeId, NodeKind, MeshId, Scene, Appearance};
/// use glam::DVec3;
/// let mut scene = Scene::default();
/// scene.meshes.push(Mesh { name: Some("face".into()), node: Some(NodeId(0)),
///     positions: vec![DVec3::ZERO; 4], ..Mesh::default() });
/// scene.nodes.push(Node { name: Some("face".into()), parent: None, children: vec![],
///     kind: NodeKind::Shape { mesh: Some(MeshId(0)), appearance: Appearance::default() },
///     use_of: None, span: None });
/// scene.roots.push(NodeId(0));
/// let text = "[model]\nname = \"m\"\n[objects]\nskin = \"face\"\n[feature_points]\n\"2.1\" = { object = \"face\", vertex = 9 }\n";
/// let mut sources = SourceMap::new();
/// let (sem, _) = fdt_semantics::parse_semantics("m.toml", text, &mut sources).unwrap();
/// let errors = fdt_semantics::resolve(scene, &sem, &sources).unwrap_err();
/// assert!(sources.render_all(&errors).contains("vertex 9 is out of range"));
/// ```
pub fn resolve(
    scene: Scene,
    sem: &SemanticsFile,
    _sources: &SourceMap,
) -> Result<(FaceModel, Diagnostics), Diagnostics> {
    let mut r = Resolver {
        scene: &scene,
        sem,
        diags: Diagnostics::new(),
        world: BTreeMap::new(),
    };
    let roles = r.roles();
    r.check_skin_surface(&roles);
    let feature_points = r.feature_points();
    r.check_placement(&roles, &feature_points);
    r.missing_feature_points(&feature_points);
    if r.diags.has_errors() {
        // The frame and FAPU would only repeat the errors above as knock-on messages.
        let _ = r.fap_table();
        return Err(r.diags);
    }
    let positions: BTreeMap<FpId, DVec3> = feature_points
        .iter()
        .map(|(k, v)| (*k, v.position))
        .collect();
    let (left, right) = frame::pupils(&positions, &roles, &scene);
    let face_frame = r.frame(&positions, left, right);
    let fapu = face_frame.map(|f| r.fapu(&positions, left, right, &f));
    let fap_table = r.fap_table();
    let Resolver { diags, .. } = r;
    let (Some(face_frame), Some(Some(fapu)), Some(mut fap_table)) = (face_frame, fapu, fap_table)
    else {
        return Err(diags);
    };
    // A range the model's semantics gives is the author's; the others of a lip band are fitted
    // to the band's height on this model.
    let given: BTreeSet<u8> = sem
        .faps
        .iter()
        .filter(|o| o.value.get("range").is_some())
        .map(|o| o.fap)
        .collect();
    crate::lip_band::fit_ranges(&mut fap_table, &positions, &face_frame, &fapu, &given);
    if diags.has_errors() {
        return Err(diags);
    }
    let absent_feature_points = sem
        .absent
        .iter()
        .map(|a| (a.id, a.reason.clone()))
        .collect();
    Ok((
        FaceModel {
            name: sem.model.name.value.clone(),
            scene,
            roles,
            feature_points,
            absent_feature_points,
            frame: face_frame,
            fapu,
            fap_table,
        },
        diags,
    ))
}

struct Resolver<'a> {
    scene: &'a Scene,
    sem: &'a SemanticsFile,
    diags: Diagnostics,
    world: BTreeMap<MeshId, Vec<DVec3>>,
}

/// How a name was found in the scene.
enum Found {
    Node(NodeId, Vec<MeshId>),
    Mesh(MeshId),
}

impl Resolver<'_> {
    /// Where to point for a problem of the whole model: the `[feature_points]` header if there
    /// is one, else the model's name.
    fn model_site(&self) -> SrcSpan {
        self.sem
            .section("feature_points")
            .unwrap_or(self.sem.model.name.at)
    }

    fn err(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    /// Every name a user could mean: node names and mesh names, sorted, once each.
    fn scene_names(&self) -> Vec<&str> {
        let mut v: Vec<&str> = self
            .scene
            .nodes
            .iter()
            .filter(|n| n.use_of.is_none())
            .filter_map(|n| n.name.as_deref())
            .chain(self.scene.meshes.iter().filter_map(|m| m.name.as_deref()))
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    fn find(&self, name: &str) -> Option<Found> {
        if let Some(n) = self.scene.find_node(name) {
            return Some(Found::Node(n, self.scene.meshes_under(n)));
        }
        self.scene.find_mesh(name).map(Found::Mesh)
    }

    fn unknown_object(&mut self, what: &str, obj: &Located<String>) {
        let names = self.scene_names();
        let mut d = Diagnostic::error(format!("{what}: no object `{}` in the scene", obj.value))
            .with_code("semantics::unknown-object")
            .with_label(obj.at.file, obj.at.span, "not in the scene");
        d = match nearest(&obj.value, names.iter().copied()) {
            Some(s) => d.with_help(format!("did you mean `{s}`?")),
            None if names.is_empty() => d.with_help("the scene has no named objects"),
            None => {
                let shown: Vec<&str> = names.iter().take(12).copied().collect();
                let more = if names.len() > shown.len() {
                    ", …"
                } else {
                    ""
                };
                d.with_help(format!(
                    "the scene's objects are: {}{more}",
                    shown.join(", ")
                ))
            }
        };
        self.err(d);
    }

    fn roles(&mut self) -> BTreeMap<Role, RoleObject> {
        let mut roles = BTreeMap::new();
        let mut by_object: BTreeMap<String, (Role, SrcSpan)> = BTreeMap::new();
        for b in &self.sem.objects {
            let what = format!("role `{}`", b.role.key());
            let (node, meshes) = match self.find(&b.object.value) {
                None => {
                    self.unknown_object(&what, &b.object);
                    continue;
                }
                Some(Found::Node(n, m)) => (n, m),
                Some(Found::Mesh(m)) => match self.scene.mesh(m).node {
                    Some(n) => (n, vec![m]),
                    None => {
                        self.err(
                            Diagnostic::error(format!(
                                "{what}: the mesh `{}` is not held by any node",
                                b.object.value
                            ))
                            .with_code("semantics::unknown-object")
                            .with_label(b.object.at.file, b.object.at.span, "no node")
                            .with_help("name the node (Shape, Transform or group) that holds it"),
                        );
                        continue;
                    }
                },
            };
            if meshes.is_empty() {
                self.err(
                    Diagnostic::error(format!(
                        "{what}: the object `{}` has no mesh",
                        b.object.value
                    ))
                    .with_code("semantics::empty-object")
                    .with_label(b.object.at.file, b.object.at.span, "no geometry below it")
                    .with_help("name an object that holds an IndexedFaceSet or mesh"),
                );
                continue;
            }
            if let Some((other, at)) = by_object.get(&b.object.value) {
                self.err(
                    Diagnostic::warning(format!(
                        "`{}` plays two roles: `{}` and `{}`",
                        b.object.value,
                        other.key(),
                        b.role.key()
                    ))
                    .with_code("semantics::shared-object")
                    .with_label(b.object.at.file, b.object.at.span, "second role")
                    .with_label(at.file, at.span, "first role")
                    .with_help("a FAP that moves one role will move the other too; split the object if that is not meant"),
                );
            } else {
                by_object.insert(b.object.value.clone(), (b.role.clone(), b.object.at));
            }
            roles.insert(
                b.role.clone(),
                RoleObject {
                    node,
                    name: b.object.value.clone(),
                    meshes,
                },
            );
        }
        roles
    }

    /// A skin without area cannot be a face: every vertex at one point, every triangle of zero
    /// area, or no triangles at all. Checked here because a `[frame]` and `[fapu]` override would
    /// otherwise let such a skin through to build an empty table.
    fn check_skin_surface(&mut self, roles: &BTreeMap<Role, RoleObject>) {
        let Some(skin) = roles.get(&Role::Skin) else {
            return;
        };
        let Some(binding) = self.sem.objects.iter().find(|b| b.role == Role::Skin) else {
            return;
        };
        let at = binding.object.at;
        let (mut vertices, mut triangles, mut area) = (0usize, 0usize, 0.0f64);
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for &m in &skin.meshes {
            let scene = self.scene;
            let world = self.world(m);
            vertices += world.len();
            for p in world {
                lo = lo.min(*p);
                hi = hi.max(*p);
            }
            for t in &scene.mesh(m).triangles {
                let corner = |i: u32| world.get(i as usize).copied();
                if let (Some(a), Some(b), Some(c)) = (corner(t[0]), corner(t[1]), corner(t[2])) {
                    triangles += 1;
                    area += 0.5 * (b - a).cross(c - a).length();
                }
            }
        }
        let name = &binding.object.value;
        let size = (hi - lo).length();
        let coordinates = "check the skin's coordinates (a Transform with scale 0? all points on one line?), or bind `skin` to the face's surface mesh";
        let (msg, label, help) = if vertices == 0 {
            // Reported where a feature point indexes it ("has 0 vertices").
            return;
        } else if triangles == 0 {
            (
                format!("the skin `{name}` has no triangles"),
                format!("{vertices} vertices, no faces"),
                "give the skin its faces (OBJ `f` lines, VRML `coordIndex`, glTF triangles), or bind `skin` to the object that has them",
            )
        } else if size == 0.0 {
            (
                format!(
                    "the skin `{name}` is degenerate: all its {vertices} vertices are at one point ({}, {}, {})",
                    lo.x, lo.y, lo.z
                ),
                "no extent".to_string(),
                coordinates,
            )
        } else if area <= 1e-12 * size * size {
            (
                if triangles == 1 {
                    format!("the skin `{name}` has no area: its only triangle has zero area")
                } else {
                    format!(
                        "the skin `{name}` has no area: all its {triangles} triangles have zero area"
                    )
                },
                "zero-area surface".to_string(),
                coordinates,
            )
        } else {
            return;
        };
        self.err(
            Diagnostic::error(msg)
                .with_code("semantics::degenerate-skin")
                .with_label(at.file, at.span, label)
                .with_note("the FAPs move skin vertices over a surface; a skin without area has no face to animate")
                .with_help(help),
        );
    }

    /// Feature points on the object of a role for another part of the head (the left pupil on
    /// the tongue) are errors; a tongue point on the skin while the model has a tongue object
    /// is a warning. See [`crate::placement`].
    fn check_placement(
        &mut self,
        roles: &BTreeMap<Role, RoleObject>,
        fps: &BTreeMap<FpId, FeaturePoint>,
    ) {
        let mut seen = std::collections::BTreeSet::new();
        for b in &self.sem.feature_points {
            let object = match &b.spec {
                FpSpec::Vertex { object, .. } | FpSpec::Centroid { object, .. } => object,
                FpSpec::Point(_) => continue,
            };
            // Only the binding that was kept (duplicates are reported by the parser).
            if !seen.insert(b.id) {
                continue;
            }
            let mesh = match fps.get(&b.id).map(|f| &f.source) {
                Some(FpSource::Vertex { mesh, .. } | FpSource::Centroid { mesh, .. }) => *mesh,
                _ => continue,
            };
            // The most specific roles holding the mesh: a role bound to a group around the whole
            // head (an extra `head`, a skin that is the root) also holds the tongue.
            let holders: Vec<(&Role, &RoleObject)> = roles
                .iter()
                .filter(|(_, o)| o.meshes.contains(&mesh))
                .collect();
            let Some(fewest) = holders.iter().map(|(_, o)| o.meshes.len()).min() else {
                continue;
            };
            let specific: Vec<&Role> = holders
                .iter()
                .filter(|(_, o)| o.meshes.len() == fewest)
                .map(|(r, _)| *r)
                .collect();
            let what = standard().fp(b.id).map_or(String::new(), |d| {
                let mut c = d.description.chars();
                c.next().map_or(String::new(), |f| {
                    format!(" ({}{})", f.to_lowercase(), c.as_str())
                })
            });
            let home = home_roles(b.id);
            let home_bound = home
                .iter()
                .find_map(|r| roles.get(r).map(|o| (r, o.name.clone())));
            if !specific.iter().any(|r| allowed_on(b.id, r)) {
                let role = specific.first().map_or("", |r| r.key());
                let help = match &home_bound {
                    Some((r, name)) => format!(
                        "did you mean `object = \"{name}\"` (the `{}` object)?",
                        r.key()
                    ),
                    None => match roles.get(&Role::Skin) {
                        Some(o) => format!(
                            "give {} on the skin `{}`, or as an explicit `point`",
                            b.id, o.name
                        ),
                        None => format!("give {} as an explicit `point`", b.id),
                    },
                };
                self.err(
                    Diagnostic::error(format!(
                        "feature point {}{what} is on `{}`, the `{role}` object",
                        b.id, object.value
                    ))
                    .with_code("semantics::fp-wrong-object")
                    .with_label(
                        object.at.file,
                        object.at.span,
                        format!("the `{role}` object"),
                    )
                    .with_note(format!("{} belongs on {}", b.id, home_words(b.id)))
                    .with_help(help),
                );
                continue;
            }
            // A tongue point on the skin while the model has a tongue: FAPs 43–47 would move the
            // skin around the point instead of the tongue. (No FAP moves the teeth points.)
            if home.first() == Some(&Role::Tongue)
                && specific.iter().all(|r| **r == Role::Skin)
                && let Some((r, name)) = home_bound
            {
                self.err(
                    Diagnostic::warning(format!(
                        "feature point {}{what} is on the skin, but the model has a `{}` object `{name}`",
                        b.id,
                        r.key()
                    ))
                    .with_code("semantics::fp-on-skin")
                    .with_label(object.at.file, object.at.span, "the skin")
                    .with_note(format!(
                        "the FAPs that move {} move the object it is on",
                        b.id
                    ))
                    .with_help(format!("did you mean `object = \"{name}\"`?")),
                );
            }
        }
    }

    /// The mesh a feature point's object names: the node's only mesh, or the mesh of that name.
    fn fp_mesh(&mut self, id: FpId, obj: &Located<String>) -> Option<MeshId> {
        let what = format!("feature point {id}");
        // A role key (`object = "skin"`) stands for the object bound to that role, unless the
        // scene has an object of that name.
        let found = self.find(&obj.value).or_else(|| {
            self.sem
                .objects
                .iter()
                .find(|b| b.role.key() == obj.value)
                .and_then(|b| self.find(&b.object.value))
        });
        match found {
            None => {
                self.unknown_object(&what, obj);
                None
            }
            Some(Found::Mesh(m)) => Some(m),
            Some(Found::Node(_, meshes)) => match meshes.as_slice() {
                [m] => Some(*m),
                [] => {
                    self.err(
                        Diagnostic::error(format!(
                            "{what}: the object `{}` has no mesh",
                            obj.value
                        ))
                        .with_code("semantics::empty-object")
                        .with_label(obj.at.file, obj.at.span, "no geometry below it")
                        .with_help("name the object that holds the vertex"),
                    );
                    None
                }
                many => {
                    if let Some(m) = self.scene.find_mesh(&obj.value)
                        && many.contains(&m)
                    {
                        return Some(m);
                    }
                    let labels: Vec<String> =
                        many.iter().map(|&m| self.scene.mesh_label(m)).collect();
                    self.err(
                        Diagnostic::error(format!(
                            "{what}: the object `{}` has {} meshes, so a vertex index is ambiguous",
                            obj.value,
                            many.len()
                        ))
                        .with_code("semantics::ambiguous-object")
                        .with_label(obj.at.file, obj.at.span, "several meshes")
                        .with_help(format!("name one of its meshes: {}", labels.join(", "))),
                    );
                    None
                }
            },
        }
    }

    fn world(&mut self, mesh: MeshId) -> &[DVec3] {
        let scene = self.scene;
        self.world
            .entry(mesh)
            .or_insert_with(|| scene.world_positions(mesh))
    }

    fn vertex(&mut self, id: FpId, mesh: MeshId, v: &Located<u32>) -> Option<DVec3> {
        let n = self.scene.mesh(mesh).positions.len();
        if (v.value as usize) < n {
            return self.world(mesh).get(v.value as usize).copied();
        }
        let label = self.scene.mesh_label(mesh);
        self.err(
            Diagnostic::error(format!(
                "feature point {id}: vertex {} is out of range",
                v.value
            ))
            .with_code("semantics::vertex-out-of-range")
            .with_label(v.at.file, v.at.span, format!("`{label}` has {n} vertices"))
            .with_help(if n == 0 {
                format!("`{label}` has no vertices")
            } else {
                format!(
                    "vertex indices of `{label}` are 0 to {}, counted from 0 as in the file",
                    n - 1
                )
            }),
        );
        None
    }

    fn feature_points(&mut self) -> BTreeMap<FpId, FeaturePoint> {
        let mut out = BTreeMap::new();
        let mut by_vertex: BTreeMap<(MeshId, u32), (FpId, SrcSpan)> = BTreeMap::new();
        for b in &self.sem.feature_points {
            if out.contains_key(&b.id) {
                // The parser reports duplicates; keep the first.
                continue;
            }
            let (position, source) = match &b.spec {
                FpSpec::Point(p) => (Some(p.value), FpSource::Point),
                FpSpec::Vertex { object, vertex } => {
                    let Some(mesh) = self.fp_mesh(b.id, object) else {
                        continue;
                    };
                    let pos = self.vertex(b.id, mesh, vertex);
                    if pos.is_some() {
                        if let Some((other, at)) = by_vertex.get(&(mesh, vertex.value)) {
                            self.err(
                                Diagnostic::warning(format!(
                                    "feature points {other} and {} are the same vertex {}",
                                    b.id, vertex.value
                                ))
                                .with_code("semantics::shared-vertex")
                                .with_label(vertex.at.file, vertex.at.span, format!("{} here", b.id))
                                .with_label(at.file, at.span, format!("{other} here"))
                                .with_help("two feature points on one vertex is usually a typo in a vertex number"),
                            );
                        } else {
                            by_vertex.insert((mesh, vertex.value), (b.id, vertex.at));
                        }
                    }
                    (
                        pos,
                        FpSource::Vertex {
                            mesh,
                            vertex: vertex.value,
                        },
                    )
                }
                FpSpec::Centroid { object, vertices } => {
                    let Some(mesh) = self.fp_mesh(b.id, object) else {
                        continue;
                    };
                    let mut sum = DVec3::ZERO;
                    let mut ok = true;
                    for v in vertices {
                        match self.vertex(b.id, mesh, v) {
                            Some(p) => sum += p,
                            None => ok = false,
                        }
                    }
                    let pos = (ok && !vertices.is_empty()).then(|| sum / vertices.len() as f64);
                    (
                        pos,
                        FpSource::Centroid {
                            mesh,
                            vertices: vertices.iter().map(|v| v.value).collect(),
                        },
                    )
                }
            };
            if let Some(position) = position {
                out.insert(
                    b.id,
                    FeaturePoint {
                        id: b.id,
                        position,
                        source,
                    },
                );
            }
        }
        out
    }

    fn missing_feature_points(&mut self, fps: &BTreeMap<FpId, FeaturePoint>) {
        let std = standard();
        let missing: Vec<FpId> = std
            .feature_points
            .keys()
            .filter(|id| !fps.contains_key(id) && self.sem.absent(**id).is_none())
            .filter(|id| self.sem.feature_point(**id).is_none())
            .copied()
            .collect();
        if missing.is_empty() {
            return;
        }
        let mut d = Diagnostic::warning(format!(
            "{} feature point{} of the standard {} neither given nor declared absent",
            missing.len(),
            if missing.len() == 1 { "" } else { "s" },
            if missing.len() == 1 { "is" } else { "are" }
        ))
        .with_code("semantics::missing-fp")
        .with_label(
            self.sem.model.name.at.file,
            self.sem.model.name.at.span,
            "in this model",
        );
        let mut by_group: BTreeMap<u8, Vec<String>> = BTreeMap::new();
        for id in &missing {
            by_group.entry(id.group).or_default().push(id.to_string());
        }
        for (g, ids) in by_group {
            d = d.with_note(format!("group {g}: {}", ids.join(" ")));
        }
        let mut fap_numbers: Vec<u8> = missing
            .iter()
            .filter_map(|id| std.fp(*id))
            .flat_map(|f| f.affected_by.iter().copied())
            .collect();
        fap_numbers.sort_unstable();
        fap_numbers.dedup();
        let faps: Vec<String> = fap_numbers.iter().map(u8::to_string).collect();
        if !faps.is_empty() {
            d = d.with_note(format!(
                "FAPs that move them cannot be modelled: {}",
                faps.join(" ")
            ));
        }
        d = d.with_help(
            "give them in [feature_points], or list them in [absent] with the reason (e.g. `\"6.1\" = \"no tongue\"`)",
        );
        self.err(d);
    }

    fn frame(
        &mut self,
        fps: &BTreeMap<FpId, DVec3>,
        left: Option<frame::Pupil>,
        right: Option<frame::Pupil>,
    ) -> Option<FaceFrame> {
        if let Some(o) = &self.sem.frame {
            let origin = o.origin.as_ref().map_or_else(
                || match (left, right) {
                    (Some(l), Some(r)) => (l.position + r.position) * 0.5,
                    _ => DVec3::ZERO,
                },
                |p| p.value,
            );
            let Some(f) = frame::from_axes(o.x.value, o.y.value, origin) else {
                self.err(
                    Diagnostic::error("the [frame] axes do not span a plane")
                        .with_code("semantics::bad-frame")
                        .with_label(o.at.file, o.at.span, "degenerate frame")
                        .with_help("give perpendicular, non-zero `x` (face's left) and `y` (up)"),
                );
                return None;
            };
            // The explicit frame should agree with the pupils, if they are known.
            if let (Some(l), Some(r)) = (left, right)
                && (l.position - r.position).dot(f.x) < 0.0
            {
                self.err(
                    Diagnostic::warning(
                        "the [frame] x axis points to the face's right: the left pupil (3.5) lies at −x of the right (3.6)",
                    )
                    .with_code("semantics::frame-flipped")
                    .with_label(o.x.at.file, o.x.at.span, "x should point to the face's left")
                    .with_help("x is the face's own left (the viewer's right); check the sign of `x` or the labels 3.5/3.6"),
                );
            }
            return Some(f);
        }
        let derived = match frame::derive(fps, left, right) {
            Ok(d) => d,
            Err(e) => {
                let (msg, help) = match e {
                    FrameError::NoPupil(l) => {
                        let (p, lids, role) = if l {
                            ("3.5", "3.1 and 3.3", "left_eye")
                        } else {
                            ("3.6", "3.2 and 3.4", "right_eye")
                        };
                        (
                            format!(
                                "cannot derive the face frame: no {} pupil ({p}), no eyelid points {lids}, no `{role}` object",
                                if l { "left" } else { "right" }
                            ),
                            format!("give {p} in [feature_points], or set the frame explicitly in [frame] (x = face's left, y = up)"),
                        )
                    }
                    FrameError::PupilsCoincide => (
                        "cannot derive the face frame: the left and right pupils are at the same place".to_string(),
                        "check the vertices of 3.5 and 3.6, or set [frame]".to_string(),
                    ),
                    FrameError::NoChin => (
                        "cannot derive the face frame: no point below the eyes (2.1 bottom of the chin, 2.10, 8.2, 2.3, 2.2, 8.1 or 9.15)".to_string(),
                        "give 2.1 in [feature_points], or set [frame]".to_string(),
                    ),
                    FrameError::ChinOnEyeLine(c) => (
                        format!("cannot derive the face frame: {c} lies on the line through the pupils"),
                        format!("check the vertex of {c} and of the pupils, or set [frame]"),
                    ),
                };
                let at = self.model_site();
                self.err(
                    Diagnostic::error(msg)
                        .with_code("semantics::no-frame")
                        .with_label(at.file, at.span, "in this model")
                        .with_help(help),
                );
                return None;
            }
        };
        for (p, side, lids, role) in [
            (derived.left, "3.5", "3.1 and 3.3", "left_eye"),
            (derived.right, "3.6", "3.2 and 3.4", "right_eye"),
        ] {
            let how = match p.source {
                PupilSource::FeaturePoint => continue,
                PupilSource::Eyelids => format!("the midpoint of the eyelid points {lids}"),
                PupilSource::EyeObject => {
                    format!("the centre of the `{role}` object's bounding box")
                }
            };
            let at = self.sem.model.name.at;
            self.err(
                Diagnostic::warning(format!(
                    "pupil {side} is not given; {how} stands in for it (face frame, ES0, ENS0)"
                ))
                .with_code("semantics::pupil-derived")
                .with_label(at.file, at.span, "in this model")
                .with_help(format!(
                    "give {side} in [feature_points] for an exact frame"
                )),
            );
        }
        if derived.chin != FpId::new(2, 1) {
            let at = self.sem.model.name.at;
            self.err(
                Diagnostic::warning(format!(
                    "the chin 2.1 is not given; {} gives the face's up direction",
                    derived.chin
                ))
                .with_code("semantics::chin-derived")
                .with_label(at.file, at.span, "in this model")
                .with_help("give 2.1, or set [frame], if the face frame looks tilted"),
            );
        }
        // A nose behind the eyes means left and right are swapped (z = x × y points backwards).
        if let Some(&nose) = fps.get(&FpId::new(9, 3))
            && derived.frame.to_face(nose).z < 0.0
        {
            let at = self
                .sem
                .feature_point(FpId::new(3, 5))
                .map_or(self.sem.model.name.at, |b| b.id_at);
            self.err(
                Diagnostic::warning(
                    "in the derived face frame the nose tip 9.3 is behind the eyes: are 3.5 and 3.6 swapped?",
                )
                .with_code("semantics::frame-flipped")
                .with_label(at.file, at.span, "3.5 must be the face's LEFT pupil")
                .with_help("3.5 is the face's own left pupil, on the viewer's right; 3.6 the other"),
            );
        }
        Some(derived.frame)
    }

    fn fapu(
        &mut self,
        fps: &BTreeMap<FpId, DVec3>,
        left: Option<frame::Pupil>,
        right: Option<frame::Pupil>,
        frame: &FaceFrame,
    ) -> Option<Fapu> {
        let mut x0 = BTreeMap::new();
        let mut ok = true;
        // ES0 first: the others are judged against it.
        let order = [
            FapuKind::Es,
            FapuKind::Irisd,
            FapuKind::Ens,
            FapuKind::Mns,
            FapuKind::Mw,
        ];
        debug_assert_eq!(order.len(), MEASURED.len());
        for kind in order {
            let name = neutral_name(kind);
            if let Some(o) = self.sem.fapu_override(kind) {
                x0.insert(kind, o.value.value);
                continue;
            }
            let es0 = x0.get(&FapuKind::Es).copied();
            if kind == FapuKind::Irisd {
                self.check_eyelid_symmetry(fps, frame);
            }
            match measure(kind, fps, left, right, frame) {
                Ok(v) => {
                    // Closed or squinting eyes: estimate the iris from the eye separation.
                    if kind == FapuKind::Irisd
                        && let Some(es0) = es0
                        && (v <= 0.0 || plausibility(kind, v, es0) != Plausibility::Plausible)
                    {
                        let est = estimate_irisd0(es0);
                        self.warn_estimated_irisd(Some(v), est, es0);
                        x0.insert(kind, est);
                        continue;
                    }
                    if v <= 0.0 {
                        ok = false;
                        self.bad_sign(kind, v);
                        continue;
                    }
                    if let Some(es0) = es0
                        && let Plausibility::Implausible {
                            ratio,
                            typical,
                            window,
                        } = plausibility(kind, v, es0)
                    {
                        let def = standard().fapu_def(kind);
                        let at = self.fapu_site(kind);
                        self.err(
                            Diagnostic::warning(format!(
                                "{name} = {v:.4} is {ratio:.2} × ES0; a neutral face has about {typical:.2} ({:.2} to {:.2})",
                                window.0, window.1
                            ))
                            .with_code("semantics::fapu-implausible")
                            .with_label(at.file, at.span, format!("{name} measured from these points"))
                            .with_note(format!(
                                "{name}: {} ({})",
                                def.map_or("", |d| d.description.as_str()),
                                def.map_or("", |d| d.definition.as_str())
                            ))
                            .with_note(implausible_reason(kind, ratio > typical))
                            .with_help(format!(
                                "check the feature points, or set `{name} = …` in [fapu] (model units, before /1024)"
                            )),
                        );
                    }
                    x0.insert(kind, v);
                }
                Err(missing) => {
                    if kind == FapuKind::Irisd
                        && let Some(es0) = es0
                    {
                        let est = estimate_irisd0(es0);
                        self.warn_estimated_irisd(None, est, es0);
                        x0.insert(kind, est);
                        continue;
                    }
                    ok = false;
                    let ids: Vec<String> = missing.0.iter().map(FpId::to_string).collect();
                    let at = self.model_site();
                    self.err(
                        Diagnostic::error(format!(
                            "cannot measure {name}: feature point{} {} missing",
                            if ids.len() == 1 { "" } else { "s" },
                            ids.join(", ")
                        ))
                        .with_code("semantics::fapu-missing-fp")
                        .with_label(at.file, at.span, "in this model")
                        .with_note(
                            standard()
                                .fapu_def(kind)
                                .map_or(String::new(), |d| format!("{name} = {}", d.definition)),
                        )
                        .with_help(format!(
                            "give {} in [feature_points], or set `{name} = …` in [fapu] (model units, before /1024)",
                            ids.join(" and ")
                        )),
                    );
                }
            }
        }
        if !ok {
            return None;
        }
        let get = |k| x0.get(&k).copied().unwrap_or(0.0) / 1024.0;
        let au = self
            .sem
            .fapu_override(FapuKind::Au)
            .map_or(standard().au, |o| o.value.value);
        Some(Fapu {
            irisd: get(FapuKind::Irisd),
            es: get(FapuKind::Es),
            ens: get(FapuKind::Ens),
            mns: get(FapuKind::Mns),
            mw: get(FapuKind::Mw),
            au,
        })
    }

    /// Where to point for a FAPU measured from feature points: the first of its points.
    fn fapu_site(&self, kind: FapuKind) -> SrcSpan {
        standard()
            .fapu_def(kind)
            .and_then(|d| d.fps.iter().find_map(|id| self.sem.feature_point(*id)))
            .map_or(self.sem.model.name.at, |b| b.id_at)
    }

    fn warn_estimated_irisd(&mut self, measured: Option<f64>, est: f64, es0: f64) {
        let at = self.fapu_site(FapuKind::Irisd);
        let typical = est / es0;
        let what = match measured {
            Some(v) => format!("IRISD0 measured as {v:.4} is implausible (eyes closed?)"),
            None => "IRISD0 cannot be measured (no eyelid points 3.1/3.3 or 3.2/3.4)".to_string(),
        };
        self.err(
            Diagnostic::warning(format!(
                "{what}; estimated as {typical:.3} × ES0 = {est:.4}"
            ))
            .with_code("semantics::fapu-estimated")
            .with_label(at.file, at.span, "IRISD0 is measured from here")
            .with_note("IRISD0 is the distance between the upper and lower eyelid of the neutral face, eyelids tangent to the iris")
            .with_help("set `IRISD0 = …` in [fapu] to the iris diameter in model units"),
        );
    }

    /// One eye much more open than the other: the scan is not neutral (a wink, a squint).
    fn check_eyelid_symmetry(&mut self, fps: &BTreeMap<FpId, DVec3>, frame: &FaceFrame) {
        let (Some(l), Some(r)) = eyelid_openings(fps, frame) else {
            return;
        };
        let (lo, hi) = (l.min(r), l.max(r));
        if hi > 0.0 && lo < 0.75 * hi {
            let at = self.fapu_site(FapuKind::Irisd);
            self.err(
                Diagnostic::warning(format!(
                    "the eyelid openings differ: left (3.1–3.3) {l:.4}, right (3.2–3.4) {r:.4}; IRISD0 uses the wider"
                ))
                .with_code("semantics::eyelids-asymmetric")
                .with_label(at.file, at.span, "IRISD0 is measured from here")
                .with_note("in the neutral face both eyelids are tangent to the iris")
                .with_help("check the eyelid points, or set `IRISD0 = …` in [fapu]"),
            );
        }
    }

    fn bad_sign(&mut self, kind: FapuKind, v: f64) {
        let name = neutral_name(kind);
        let at = self.fapu_site(kind);
        let def = standard().fapu_def(kind);
        self.err(
            Diagnostic::error(format!(
                "{name} measures {v:.4}: its feature points are in the wrong order in the face frame"
            ))
            .with_code("semantics::fapu-sign")
            .with_label(at.file, at.span, "measured from here")
            .with_note(format!(
                "{name} = {} must be positive (+x is the face's left, +y up)",
                def.map_or("", |d| d.definition.as_str())
            ))
            .with_help(format!(
                "check the labels (left and right swapped? upper and lower?), or set `{name} = …` in [fapu]"
            )),
        );
    }

    fn fap_table(&mut self) -> Option<FapImplTable> {
        // Parsed once per process: the embedded table does not change.
        static DEFAULT: std::sync::OnceLock<Result<FapImplTable, String>> =
            std::sync::OnceLock::new();
        let mut table = match DEFAULT.get_or_init(FapImplTable::try_standard).clone() {
            Ok(t) => t,
            Err(e) => {
                let at = self.model_site();
                self.err(
                    Diagnostic::error(format!(
                        "the built-in FAP implementation table is invalid: {e}"
                    ))
                    .with_code("semantics::fap-table")
                    .with_label(at.file, at.span, "while reading this model"),
                );
                return None;
            }
        };
        let mut ok = true;
        for o in &self.sem.faps {
            if let Err(msg) = apply_override(&mut table, o.fap, &o.value) {
                // The table's messages may start with the FAP; the diagnostic says it already.
                let msg = [format!("FAP {}: ", o.fap), format!("`faps.{}`: ", o.fap)]
                    .iter()
                    .fold(msg, |m, p| {
                        m.strip_prefix(p.as_str()).map_or(m.clone(), str::to_string)
                    });
                ok = false;
                // Point at the key the message names, if any.
                let at = o
                    .keys
                    .iter()
                    .find(|(k, _)| msg.contains(&format!("`{k}`")))
                    .map_or(o.at, |(_, at)| *at);
                let name = standard().fap(o.fap).map_or("", |f| f.name.as_str());
                self.err(
                    Diagnostic::error(format!("[faps.{}] ({name}): {msg}", o.fap))
                        .with_code("semantics::fap-override")
                        .with_label(at.file, at.span, "in this override")
                        .with_help("the fields of a FAP override are those of semantics/mpeg4/fap_impl.toml; see docs/semantics.md"),
                );
            }
        }
        for c in &self.sem.lip_contours {
            if let Err(msg) = apply_lip_contour(&mut table, &c.name, &c.value) {
                ok = false;
                // The diagnostic names the contour already.
                let prefix = format!("lip contour `{}` ", c.name);
                let msg = msg
                    .strip_prefix(prefix.as_str())
                    .unwrap_or(&msg)
                    .to_string();
                self.err(
                    Diagnostic::error(format!("[lip_contours] `{}`: {msg}", c.name))
                        .with_code("semantics::lip-contour")
                        .with_label(c.at.file, c.at.span, "in this contour")
                        .with_help("a lip contour lists its feature points from one mouth corner to the other, like [\"2.5\", \"2.9\", \"2.3\", \"2.8\", \"2.4\"]; `[]` removes it; see docs/semantics.md"),
                );
            }
        }
        ok.then_some(table)
    }
}

fn implausible_reason(kind: FapuKind, large: bool) -> &'static str {
    match (kind, large) {
        (FapuKind::Irisd, false) => "the eyes may be closed or half closed in this mesh",
        (FapuKind::Irisd, true) => "the eyes may be wide open, or the eyelid points misplaced",
        (FapuKind::Mw, true) => "the mouth may be smiling or stretched in this mesh",
        (FapuKind::Mw, false) => "the mouth may be pursed, or the lip corners misplaced",
        (FapuKind::Mns, true) => "the upper lip may be raised, or 2.2 is on the outer lip",
        (FapuKind::Mns, false) => "the mouth-nose points may be misplaced",
        (FapuKind::Ens, _) => "the nose point 9.15 or the pupils may be misplaced",
        _ => "a feature point may be misplaced",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fdt_scene::{Appearance, GroupKind, Mesh, Node, NodeKind};

    /// A named shape: its positions and triangles.
    type Shape<'a> = (&'a str, Vec<DVec3>, Vec<[u32; 3]>);

    /// A scene of one Group `Head` holding a Shape per `(name, positions, triangles)`.
    fn scene(shapes: &[Shape]) -> Scene {
        let mut s = Scene::default();
        s.nodes.push(Node {
            name: Some("Head".into()),
            parent: None,
            children: Vec::new(),
            kind: NodeKind::Group(GroupKind::Group),
            use_of: None,
            span: None,
        });
        s.roots.push(NodeId(0));
        for (name, positions, triangles) in shapes {
            let node = NodeId(s.nodes.len() as u32);
            let mesh = MeshId(s.meshes.len() as u32);
            s.meshes.push(Mesh {
                name: Some(format!("{name}Mesh")),
                node: Some(node),
                positions: positions.clone(),
                triangles: triangles.clone(),
                ..Mesh::default()
            });
            s.nodes.push(Node {
                name: Some((*name).into()),
                parent: Some(NodeId(0)),
                children: Vec::new(),
                kind: NodeKind::Shape {
                    mesh: Some(mesh),
                    appearance: Appearance::default(),
                },
                use_of: None,
                span: None,
            });
            s.nodes[0].children.push(node);
        }
        s
    }

    fn square(z: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let p = |x, y| DVec3::new(x, y, z);
        (
            vec![p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0)],
            vec![[0, 1, 2], [0, 2, 3]],
        )
    }

    /// A semantics file binding `objects`, giving `fps`, with frame and FAPU overrides so that
    /// only the checks under test can fail.
    fn semantics(objects: &str, fps: &str) -> String {
        format!(
            "[model]\nname = \"t\"\n[objects]\n{objects}\n[feature_points]\n{fps}\n[frame]\nx = [1, 0, 0]\ny = [0, 1, 0]\n[fapu]\nIRISD0 = 1.0\nES0 = 1.0\nENS0 = 1.0\nMNS0 = 1.0\nMW0 = 1.0\n"
        )
    }

    /// Resolves; returns the rendered diagnostics and whether resolution succeeded.
    fn run(scene: Scene, text: &str) -> (String, bool) {
        let mut sources = SourceMap::new();
        let (sem, _) = crate::parse_semantics("t.toml", text, &mut sources).unwrap();
        match resolve(scene, &sem, &sources) {
            Ok((_, d)) => (sources.render_all(&d), true),
            Err(d) => (sources.render_all(&d), false),
        }
    }

    fn face_tongue() -> Scene {
        let (sp, st) = square(0.0);
        let (tp, tt) = square(-1.0);
        scene(&[("Face", sp, st), ("Tongue", tp, tt)])
    }

    #[test]
    fn a_good_skin_resolves() {
        let (sp, st) = square(0.0);
        let (text, ok) = run(
            scene(&[("Face", sp, st)]),
            &semantics(
                "skin = \"Face\"",
                "\"2.1\" = { object = \"Face\", vertex = 0 }",
            ),
        );
        assert!(ok, "{text}");
        assert!(!text.contains("degenerate-skin"), "{text}");
    }

    #[test]
    fn a_skin_without_area_is_an_error_at_its_binding() {
        let line = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(3.0, 0.0, 0.0),
        ];
        let one_point = vec![DVec3::ONE; 4];
        for (positions, triangles, want) in [
            (
                line.clone(),
                vec![[0, 1, 2], [1, 3, 2]],
                "all its 2 triangles have zero area",
            ),
            (
                line.clone(),
                vec![[0, 1, 2]],
                "its only triangle has zero area",
            ),
            (
                one_point,
                vec![[0, 1, 2]],
                "all its 4 vertices are at one point (1, 1, 1)",
            ),
            (line, vec![], "has no triangles"),
        ] {
            let (text, ok) = run(
                scene(&[("Face", positions, triangles)]),
                &semantics(
                    "skin = \"Face\"",
                    "\"2.1\" = { object = \"Face\", vertex = 0 }",
                ),
            );
            assert!(!ok, "{text}");
            assert!(text.contains("error[semantics::degenerate-skin]"), "{text}");
            assert!(text.contains(want), "{want}: {text}");
            // At the `skin = "Face"` value.
            assert!(text.contains("t.toml:4:8"), "{text}");
        }
    }

    #[test]
    fn a_pupil_on_the_tongue_is_an_error_with_the_right_object_as_hint() {
        let (sp, st) = square(0.0);
        let (tp, tt) = square(-1.0);
        let (ep, et) = square(0.5);
        let text = semantics(
            "skin = \"Face\"\ntongue = \"Tongue\"\nleft_eye = \"LeftEye\"",
            "\"3.5\" = { object = \"Tongue\", vertex = 0 }",
        );
        let (out, ok) = run(
            scene(&[("Face", sp, st), ("Tongue", tp, tt), ("LeftEye", ep, et)]),
            &text,
        );
        assert!(!ok, "{out}");
        assert!(
            out.contains("error[semantics::fp-wrong-object]: feature point 3.5 (center of the pupil of left eye) is on `Tongue`, the `tongue` object"),
            "{out}"
        );
        assert!(out.contains("t.toml:8:20"), "{out}");
        assert!(
            out.contains("did you mean `object = \"LeftEye\"` (the `left_eye` object)?"),
            "{out}"
        );
    }

    #[test]
    fn a_chin_on_the_tongue_is_an_error_pointing_at_the_skin() {
        let (out, ok) = run(
            face_tongue(),
            &semantics(
                "skin = \"Face\"\ntongue = \"Tongue\"",
                "\"2.1\" = { object = \"Tongue\", vertex = 1 }",
            ),
        );
        assert!(!ok, "{out}");
        assert!(out.contains("2.1 belongs on the skin"), "{out}");
        assert!(out.contains("give 2.1 on the skin `Face`"), "{out}");
    }

    #[test]
    fn points_on_their_own_objects_and_on_unbound_objects_pass() {
        let (out, ok) = run(
            face_tongue(),
            &semantics(
                "skin = \"Face\"\ntongue = \"Tongue\"",
                "\"2.1\" = { object = \"Face\", vertex = 0 }\n\"6.1\" = { object = \"Tongue\", vertex = 2 }",
            ),
        );
        assert!(ok, "{out}");
        assert!(
            !out.contains("fp-wrong-object") && !out.contains("fp-on-skin"),
            "{out}"
        );
        // Without a tongue role, the tongue object is not judged.
        let (out, ok) = run(
            face_tongue(),
            &semantics(
                "skin = \"Face\"",
                "\"2.1\" = { object = \"Tongue\", vertex = 0 }",
            ),
        );
        assert!(ok, "{out}");
    }

    #[test]
    fn the_most_specific_role_decides() {
        // An extra role around the whole head holds the tongue too; the tongue role decides.
        let text = semantics(
            "skin = \"Face\"\ntongue = \"Tongue\"\n[objects.extra]\nhead = \"Head\"",
            "\"3.5\" = { object = \"Tongue\", vertex = 0 }",
        );
        let (out, ok) = run(face_tongue(), &text);
        assert!(!ok, "{out}");
        assert!(out.contains("fp-wrong-object"), "{out}");
    }

    #[test]
    fn a_tongue_point_on_the_skin_of_a_head_with_a_tongue_warns() {
        let (out, ok) = run(
            face_tongue(),
            &semantics(
                "skin = \"Face\"\ntongue = \"Tongue\"",
                "\"6.1\" = { object = \"Face\", vertex = 0 }",
            ),
        );
        assert!(ok, "{out}");
        assert!(
            out.contains("warning[semantics::fp-on-skin]: feature point 6.1 (tip of the tongue) is on the skin, but the model has a `tongue` object `Tongue`"),
            "{out}"
        );
    }
}
