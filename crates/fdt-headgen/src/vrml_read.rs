//! A reader for the VRML97 subset the generated head and the hand-written test head use
//! (DEF/USE, Group, Transform, Shape, Appearance, Material, IndexedFaceSet with Coordinate,
//! TextureCoordinate and Color; other nodes are kept by type name), into an [`fdt_scene::Scene`].
//!
//! It exists so the pictures and the generator's tests can read the shipped VRML models
//! without depending on the project's full VRML front end; it is not that front end
//! (no PROTO, no ROUTE, no error recovery).

use fdt_scene::{
    Appearance, AxisAngle, GroupKind, Material, MaterialId, Mesh, MeshId, Node, NodeId, NodeKind,
    Polygons, Scene, TransformFields,
};
use glam::{DVec2, DVec3};

/// A parsed scene and, per mesh, its per-vertex colours (the scene IR does not keep them).
#[derive(Debug, Clone, Default)]
pub struct VrmlScene {
    /// The scene.
    pub scene: Scene,
    /// For each mesh of `scene.meshes`, its `Color` node's colours (empty when none).
    pub colors: Vec<Vec<DVec3>>,
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Word(String),
    Num(f64),
    Str(String),
    Open,
    Close,
    LBracket,
    RBracket,
}

/// A generic node as parsed: type, DEF name, fields in file order.
#[derive(Debug, Clone)]
struct RawNode {
    def: Option<String>,
    type_name: String,
    fields: Vec<(String, Value)>,
}

#[derive(Debug, Clone)]
enum Value {
    Nums(Vec<f64>),
    Strs,
    Bool(bool),
    Node(Box<RawNode>),
    Nodes(Vec<RawNode>),
    Null,
}

fn tokenize(text: &str) -> Result<Vec<(Tok, usize)>, String> {
    let b = text.as_bytes();
    let mut i = 0;
    let mut line = 1;
    let mut out = Vec::new();
    while i < b.len() {
        let c = b[i];
        match c {
            b'\n' => {
                line += 1;
                i += 1;
            }
            b'#' => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            b' ' | b'\t' | b'\r' | b',' => i += 1,
            b'{' => {
                out.push((Tok::Open, line));
                i += 1;
            }
            b'}' => {
                out.push((Tok::Close, line));
                i += 1;
            }
            b'[' => {
                out.push((Tok::LBracket, line));
                i += 1;
            }
            b']' => {
                out.push((Tok::RBracket, line));
                i += 1;
            }
            b'"' => {
                let mut s = String::new();
                i += 1;
                let start = i;
                while i < b.len() && b[i] != b'"' {
                    if b[i] == b'\\' {
                        i += 1;
                    }
                    if b[i.min(b.len() - 1)] == b'\n' {
                        line += 1;
                    }
                    i += 1;
                }
                if i >= b.len() {
                    return Err(format!("line {line}: unterminated string"));
                }
                let raw = &text[start..i];
                let mut esc = false;
                for ch in raw.chars() {
                    if esc || ch != '\\' {
                        s.push(ch);
                        esc = false;
                    } else {
                        esc = true;
                    }
                }
                out.push((Tok::Str(s), line));
                i += 1;
            }
            _ => {
                let start = i;
                while i < b.len() && !b" \t\r\n,{}[]\"#".contains(&b[i]) {
                    i += 1;
                }
                let w = &text[start..i];
                let first = w.as_bytes()[0];
                if first.is_ascii_digit() || first == b'-' || first == b'+' || first == b'.' {
                    let v: f64 = if let Some(h) = w.strip_prefix("0x") {
                        i64::from_str_radix(h, 16)
                            .map(|v| v as f64)
                            .map_err(|_| format!("line {line}: bad number `{w}`"))?
                    } else {
                        w.parse()
                            .map_err(|_| format!("line {line}: bad number `{w}`"))?
                    };
                    out.push((Tok::Num(v), line));
                } else {
                    out.push((Tok::Word(w.to_string()), line));
                }
            }
        }
    }
    Ok(out)
}

struct Parser {
    toks: Vec<(Tok, usize)>,
    pos: usize,
}

impl Parser {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.0)
    }
    fn line(&self) -> usize {
        self.toks
            .get(self.pos)
            .or(self.toks.last())
            .map_or(0, |t| t.1)
    }
    fn next(&mut self) -> Option<Tok> {
        let t = self.toks.get(self.pos).map(|t| t.0.clone());
        self.pos += 1;
        t
    }
    fn err<T>(&self, msg: &str) -> Result<T, String> {
        Err(format!("line {}: {msg}", self.line()))
    }
    fn is_node_start(&self) -> bool {
        match (self.toks.get(self.pos), self.toks.get(self.pos + 1)) {
            (Some((Tok::Word(w), _)), _) if w == "DEF" || w == "USE" => true,
            (Some((Tok::Word(_), _)), Some((Tok::Open, _))) => true,
            _ => false,
        }
    }

    fn node(&mut self) -> Result<RawNode, String> {
        let mut def = None;
        match self.next() {
            Some(Tok::Word(w)) if w == "DEF" => match self.next() {
                Some(Tok::Word(n)) => {
                    def = Some(n);
                }
                _ => return self.err("expected a name after DEF"),
            },
            Some(Tok::Word(w)) if w == "USE" => match self.next() {
                Some(Tok::Word(n)) => {
                    return Ok(RawNode {
                        def: Some(n),
                        type_name: "USE".into(),
                        fields: Vec::new(),
                    });
                }
                _ => return self.err("expected a name after USE"),
            },
            _ => self.pos -= 1,
        }
        let type_name = match self.next() {
            Some(Tok::Word(w)) => w,
            _ => return self.err("expected a node type"),
        };
        if type_name == "PROTO" || type_name == "EXTERNPROTO" || type_name == "ROUTE" {
            return self.err("PROTO and ROUTE are not supported by this reader");
        }
        if self.next() != Some(Tok::Open) {
            return self.err(&format!("expected `{{` after {type_name}"));
        }
        let mut fields = Vec::new();
        loop {
            match self.next() {
                Some(Tok::Close) => break,
                Some(Tok::Word(f)) => {
                    let v = self.value()?;
                    fields.push((f, v));
                }
                None => return self.err(&format!("{type_name} is not closed")),
                Some(t) => return self.err(&format!("expected a field name, found {t:?}")),
            }
        }
        Ok(RawNode {
            def,
            type_name,
            fields,
        })
    }

    fn value(&mut self) -> Result<Value, String> {
        if self.is_node_start() {
            return Ok(Value::Node(Box::new(self.node()?)));
        }
        match self.peek() {
            Some(Tok::Word(w)) if w == "TRUE" || w == "FALSE" => {
                let v = w == "TRUE";
                self.pos += 1;
                Ok(Value::Bool(v))
            }
            Some(Tok::Word(w)) if w == "NULL" => {
                self.pos += 1;
                Ok(Value::Null)
            }
            Some(Tok::Str(_)) => {
                let Some(Tok::Str(s)) = self.next() else {
                    return self.err("expected a string");
                };
                {
                    let _ = s;
                    Ok(Value::Strs)
                }
            }
            Some(Tok::Num(_)) => {
                let mut v = Vec::new();
                while let Some(Tok::Num(x)) = self.peek() {
                    v.push(*x);
                    self.pos += 1;
                }
                Ok(Value::Nums(v))
            }
            Some(Tok::LBracket) => {
                self.pos += 1;
                let (mut nums, mut strs, mut nodes) = (Vec::new(), Vec::new(), Vec::new());
                loop {
                    if self.is_node_start() {
                        nodes.push(self.node()?);
                        continue;
                    }
                    match self.next() {
                        Some(Tok::RBracket) => break,
                        Some(Tok::Num(x)) => nums.push(x),
                        Some(Tok::Str(s)) => strs.push(s),
                        Some(Tok::Word(w)) if w == "TRUE" || w == "FALSE" => {
                            nums.push(f64::from(u8::from(w == "TRUE")))
                        }
                        None => return self.err("list is not closed"),
                        Some(t) => return self.err(&format!("unexpected {t:?} in a list")),
                    }
                }
                Ok(if !nodes.is_empty() {
                    Value::Nodes(nodes)
                } else if !strs.is_empty() {
                    {
                        let _ = strs;
                        Value::Strs
                    }
                } else {
                    Value::Nums(nums)
                })
            }
            _ => self.err("expected a field value"),
        }
    }
}

impl RawNode {
    fn field(&self, name: &str) -> Option<&Value> {
        self.fields.iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }
    fn nums(&self, name: &str) -> Vec<f64> {
        match self.field(name) {
            Some(Value::Nums(v)) => v.clone(),
            _ => Vec::new(),
        }
    }
    fn vec3(&self, name: &str, default: DVec3) -> DVec3 {
        let v = self.nums(name);
        if v.len() >= 3 {
            DVec3::new(v[0], v[1], v[2])
        } else {
            default
        }
    }
    fn node(&self, name: &str) -> Option<&RawNode> {
        match self.field(name) {
            Some(Value::Node(n)) => Some(n),
            _ => None,
        }
    }
    fn children(&self) -> Vec<&RawNode> {
        match self.field("children") {
            Some(Value::Nodes(v)) => v.iter().collect(),
            Some(Value::Node(n)) => vec![n],
            _ => Vec::new(),
        }
    }
}

fn triples(v: &[f64]) -> Vec<DVec3> {
    v.chunks_exact(3)
        .map(|c| DVec3::new(c[0], c[1], c[2]))
        .collect()
}

/// Reads VRML97 text of the supported subset.
///
/// ```
/// let s = fdt_headgen::vrml_read::read_vrml(
///     "#VRML V2.0 utf8\nDEF T Transform { translation 1 0 0 children [ DEF S Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2 -1] } } ] }",
/// ).unwrap();
/// let m = s.scene.find_mesh("S").or(Some(fdt_scene::MeshId(0))).unwrap();
/// assert_eq!(s.scene.world_positions(m)[1], glam::DVec3::new(2.0, 0.0, 0.0));
/// ```
pub fn read_vrml(text: &str) -> Result<VrmlScene, String> {
    if !text.starts_with("#VRML V2.0") {
        return Err("line 1: not a VRML97 file (no `#VRML V2.0` header)".into());
    }
    let mut p = Parser {
        toks: tokenize(text)?,
        pos: 0,
    };
    let mut raws = Vec::new();
    while p.peek().is_some() {
        raws.push(p.node()?);
    }
    let mut out = VrmlScene::default();
    for r in &raws {
        let id = convert(&mut out, r, None)?;
        out.scene.roots.push(id);
    }
    Ok(out)
}

fn convert(out: &mut VrmlScene, r: &RawNode, parent: Option<NodeId>) -> Result<NodeId, String> {
    let id = NodeId(out.scene.nodes.len() as u32);
    let kind = match r.type_name.as_str() {
        "Group" => NodeKind::Group(GroupKind::Group),
        "Transform" => {
            let rot = r.nums("rotation");
            let so = r.nums("scaleOrientation");
            let aa = |v: &[f64]| {
                if v.len() >= 4 {
                    AxisAngle {
                        axis: DVec3::new(v[0], v[1], v[2]),
                        angle: v[3],
                    }
                } else {
                    AxisAngle::default()
                }
            };
            NodeKind::Transform(TransformFields {
                translation: r.vec3("translation", DVec3::ZERO),
                rotation: aa(&rot),
                scale: r.vec3("scale", DVec3::ONE),
                scale_orientation: aa(&so),
                center: r.vec3("center", DVec3::ZERO),
            })
        }
        "Shape" => NodeKind::Shape {
            mesh: None,
            appearance: Appearance::default(),
        },
        other => NodeKind::Other {
            type_name: other.to_string(),
        },
    };
    let use_of = if r.type_name == "USE" {
        r.def.as_deref().and_then(|n| out.scene.find_node(n))
    } else {
        None
    };
    out.scene.nodes.push(Node {
        name: r.def.clone(),
        parent,
        children: Vec::new(),
        kind,
        use_of,
        span: None,
    });
    if r.type_name == "Shape" {
        let mut appearance = Appearance::default();
        if let Some(app) = r.node("appearance") {
            appearance.name = app.def.clone();
            if let Some(mat) = app.node("material") {
                let mut m = Material {
                    name: mat.def.clone(),
                    ..Material::default()
                };
                m.diffuse_color = mat.vec3("diffuseColor", m.diffuse_color);
                m.specular_color = mat.vec3("specularColor", m.specular_color);
                if let Some(&s) = mat.nums("shininess").first() {
                    m.shininess = s;
                }
                appearance.material = Some(MaterialId(out.scene.materials.len() as u32));
                out.scene.materials.push(m);
            }
        }
        let mut mesh_id = None;
        if let Some(g) = r.node("geometry")
            && g.type_name == "IndexedFaceSet"
        {
            let positions = g
                .node("coord")
                .map(|c| triples(&c.nums("point")))
                .unwrap_or_default();
            let mut polygons = Polygons::default();
            let mut cur = Vec::new();
            for &v in &g.nums("coordIndex") {
                if v < 0.0 {
                    if !cur.is_empty() {
                        polygons.push(&cur);
                    }
                    cur.clear();
                } else {
                    let i = v as usize;
                    if i >= positions.len() || v.fract() != 0.0 {
                        return Err(format!(
                            "{}: coordIndex {v} is outside the {} points",
                            r.def.as_deref().unwrap_or("Shape"),
                            positions.len()
                        ));
                    }
                    cur.push(i as u32);
                }
            }
            if !cur.is_empty() {
                polygons.push(&cur);
            }
            let (triangles, triangle_polygon) =
                fdt_scene::triangulate::triangulate(&positions, &polygons);
            let tex_coords = g
                .node("texCoord")
                .map(|t| {
                    t.nums("point")
                        .chunks_exact(2)
                        .map(|c| DVec2::new(c[0], c[1]))
                        .collect()
                })
                .unwrap_or_default();
            let colors = g
                .node("color")
                .map(|c| triples(&c.nums("color")))
                .unwrap_or_default();
            let mesh = Mesh {
                name: g.def.clone(),
                coord_name: g.node("coord").and_then(|c| c.def.clone()),
                node: Some(id),
                positions,
                polygons,
                triangles,
                triangle_polygon,
                tex_coords,
                ccw: true,
                solid: !matches!(g.field("solid"), Some(Value::Bool(false))),
                convex: true,
                crease_angle: g.nums("creaseAngle").first().copied().unwrap_or(0.0),
                ..Mesh::default()
            };
            mesh_id = Some(MeshId(out.scene.meshes.len() as u32));
            out.scene.meshes.push(mesh);
            out.colors.push(colors);
        }
        out.scene.nodes[id.0 as usize].kind = NodeKind::Shape {
            mesh: mesh_id,
            appearance,
        };
    }
    for c in r.children() {
        let cid = convert(out, c, Some(id))?;
        out.scene.nodes[id.0 as usize].children.push(cid);
    }
    Ok(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transforms_compose_and_names_resolve() {
        let s = read_vrml(
            "#VRML V2.0 utf8\n# c\nDEF A Transform { center 1 1 1 rotation 0 0 1 0 children [\n DEF B Transform { translation 0 2 0 children DEF S Shape { appearance Appearance { material Material { diffuseColor 1 0 0 } } geometry DEF M IndexedFaceSet { coord Coordinate { point [0 0 0 1 0 0 1 1 0 0 1 0] } coordIndex [0 1 2 3 -1] color Color { color [1 0 0, 0 1 0, 0 0 1, 1 1 1] } } } } ] }\n",
        )
        .unwrap();
        let m = s.scene.find_mesh("M").unwrap();
        assert_eq!(s.scene.mesh(m).triangles.len(), 2);
        assert_eq!(s.scene.world_positions(m)[2], DVec3::new(1.0, 3.0, 0.0));
        assert_eq!(s.colors[0].len(), 4);
        assert_eq!(s.scene.materials[0].diffuse_color, DVec3::X);
        let b = s.scene.find_node("B").unwrap();
        assert_eq!(s.scene.node(b).parent, s.scene.find_node("A"));
    }

    #[test]
    fn errors_name_the_line() {
        let e = read_vrml("#VRML V2.0 utf8\nShape {\n geometry IndexedFaceSet { coord Coordinate { point [0 0 0] } coordIndex [0 5 -1] }\n}\n").unwrap_err();
        assert!(e.contains("outside"), "{e}");
        let e = read_vrml("#VRML V2.0 utf8\nGroup {\n children [\n").unwrap_err();
        assert!(e.starts_with("line 3"), "{e}");
        assert!(read_vrml("hello").is_err());
    }
}
