//! The generic VRML97 document: every node as written, with typed field values and spans.
//!
//! Nodes live in an arena ([`Document::nodes`], addressed by [`NodeId`]). A field that holds a
//! node holds a [`NodeRef`]: the arena id of the node plus, when the file wrote `USE name`, the
//! span of that `USE`. A `USE` therefore *is* the DEF'd node (same id), as in VRML. The parser
//! registers a DEF name only after the node's body is complete, so a node can never `USE`
//! itself: the node graph is always acyclic.

use fdt_diag::{FileId, Span};
use glam::{DVec2, DVec3};

/// Index into [`Document::nodes`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub u32);

/// A reference to a node from a field or from the top level.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeRef {
    /// The node referred to.
    pub id: NodeId,
    /// `Some(span of "USE name")` when this occurrence is a `USE`; `None` for the defining one.
    pub use_span: Option<Span>,
}

impl NodeRef {
    /// True when this occurrence was written `USE name`.
    pub fn is_use(&self) -> bool {
        self.use_span.is_some()
    }
}

/// The 28 field types of VRML97 (plus `SFDouble`, accepted for MPEG-4/X3D-style files).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[allow(missing_docs)] // the names are the VRML type names
pub enum FieldType {
    SFBool,
    SFInt32,
    SFFloat,
    SFDouble,
    SFTime,
    SFVec2f,
    SFVec3f,
    SFRotation,
    SFColor,
    SFString,
    SFImage,
    SFNode,
    MFBool,
    MFInt32,
    MFFloat,
    MFDouble,
    MFTime,
    MFVec2f,
    MFVec3f,
    MFRotation,
    MFColor,
    MFString,
    MFNode,
}

impl FieldType {
    /// Every type, for look-up by name.
    pub const ALL: [FieldType; 23] = [
        FieldType::SFBool,
        FieldType::SFInt32,
        FieldType::SFFloat,
        FieldType::SFDouble,
        FieldType::SFTime,
        FieldType::SFVec2f,
        FieldType::SFVec3f,
        FieldType::SFRotation,
        FieldType::SFColor,
        FieldType::SFString,
        FieldType::SFImage,
        FieldType::SFNode,
        FieldType::MFBool,
        FieldType::MFInt32,
        FieldType::MFFloat,
        FieldType::MFDouble,
        FieldType::MFTime,
        FieldType::MFVec2f,
        FieldType::MFVec3f,
        FieldType::MFRotation,
        FieldType::MFColor,
        FieldType::MFString,
        FieldType::MFNode,
    ];

    /// The VRML spelling (`"SFVec3f"`).
    pub fn name(self) -> &'static str {
        use FieldType::*;
        match self {
            SFBool => "SFBool",
            SFInt32 => "SFInt32",
            SFFloat => "SFFloat",
            SFDouble => "SFDouble",
            SFTime => "SFTime",
            SFVec2f => "SFVec2f",
            SFVec3f => "SFVec3f",
            SFRotation => "SFRotation",
            SFColor => "SFColor",
            SFString => "SFString",
            SFImage => "SFImage",
            SFNode => "SFNode",
            MFBool => "MFBool",
            MFInt32 => "MFInt32",
            MFFloat => "MFFloat",
            MFDouble => "MFDouble",
            MFTime => "MFTime",
            MFVec2f => "MFVec2f",
            MFVec3f => "MFVec3f",
            MFRotation => "MFRotation",
            MFColor => "MFColor",
            MFString => "MFString",
            MFNode => "MFNode",
        }
    }

    /// The type spelled `name`, also accepting MPEG-4 node-class spellings such as
    /// `SF3DNode`, `MFFaceDefMeshNode` (any `SF…Node` / `MF…Node` is a node field).
    pub fn from_name(name: &str) -> Option<FieldType> {
        if let Some(t) = FieldType::ALL.iter().find(|t| t.name() == name) {
            return Some(*t);
        }
        if name.len() > 6 && name.ends_with("Node") {
            if name.starts_with("SF") {
                return Some(FieldType::SFNode);
            }
            if name.starts_with("MF") {
                return Some(FieldType::MFNode);
            }
        }
        None
    }

    /// How the value is written, for hints (`"three numbers"`).
    pub fn shape_hint(self) -> &'static str {
        use FieldType::*;
        match self {
            SFBool => "TRUE or FALSE",
            SFInt32 => "one integer",
            SFFloat | SFDouble | SFTime => "one number",
            SFVec2f => "two numbers",
            SFVec3f | SFColor => "three numbers",
            SFRotation => "four numbers (axis x y z, angle in radians)",
            SFString => "one quoted string",
            SFImage => "width height components, then width*height pixel integers",
            SFNode => "a node, `USE name` or NULL",
            MFBool => "TRUE/FALSE values in [ ]",
            MFInt32 => "integers in [ ]",
            MFFloat | MFDouble | MFTime => "numbers in [ ]",
            MFVec2f => "pairs of numbers in [ ]",
            MFVec3f | MFColor => "triples of numbers in [ ]",
            MFRotation => "groups of four numbers in [ ]",
            MFString => "quoted strings in [ ]",
            MFNode => "nodes in [ ]",
        }
    }
}

/// An `SFImage` value.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Components per pixel (1–4).
    pub components: u32,
    /// One packed integer per pixel, row by row from the bottom.
    pub pixels: Vec<u32>,
}

/// One item of a field of an unknown node, whose type the parser cannot know.
#[derive(Debug, Clone, PartialEq)]
pub enum Atom {
    /// A number.
    Number(f64),
    /// A string (unescaped).
    Str(String),
    /// `TRUE`/`FALSE`.
    Bool(bool),
}

/// A typed field value.
///
/// Float-typed values are kept as `f64` so that text written by fdt-build reads back exactly.
#[derive(Debug, Clone, PartialEq)]
#[allow(missing_docs)] // one variant per VRML field type, named after it
pub enum FieldValue {
    SFBool(bool),
    SFInt32(i32),
    SFFloat(f64),
    SFDouble(f64),
    SFTime(f64),
    SFVec2f(DVec2),
    SFVec3f(DVec3),
    /// Axis x y z and angle in radians.
    SFRotation([f64; 4]),
    SFColor(DVec3),
    SFString(String),
    SFImage(Image),
    /// `None` for `NULL`.
    SFNode(Option<NodeRef>),
    MFBool(Vec<bool>),
    MFInt32(Vec<i32>),
    MFFloat(Vec<f64>),
    MFDouble(Vec<f64>),
    MFTime(Vec<f64>),
    MFVec2f(Vec<DVec2>),
    MFVec3f(Vec<DVec3>),
    MFRotation(Vec<[f64; 4]>),
    MFColor(Vec<DVec3>),
    MFString(Vec<String>),
    MFNode(Vec<NodeRef>),
    /// `field IS interfaceField` inside a PROTO body (replaced when an instance is expanded).
    Is {
        /// The interface field named after `IS`.
        name: String,
        /// Where that name is written.
        span: Span,
    },
    /// The value of a field of a node type the parser does not know: numbers, strings and
    /// booleans as written (nodes in such fields are parsed as `SFNode`/`MFNode`).
    Generic(Vec<Atom>),
}

impl FieldValue {
    /// The field type of this value (`None` for [`FieldValue::Is`] and [`FieldValue::Generic`]).
    pub fn field_type(&self) -> Option<FieldType> {
        use FieldValue as V;
        Some(match self {
            V::SFBool(_) => FieldType::SFBool,
            V::SFInt32(_) => FieldType::SFInt32,
            V::SFFloat(_) => FieldType::SFFloat,
            V::SFDouble(_) => FieldType::SFDouble,
            V::SFTime(_) => FieldType::SFTime,
            V::SFVec2f(_) => FieldType::SFVec2f,
            V::SFVec3f(_) => FieldType::SFVec3f,
            V::SFRotation(_) => FieldType::SFRotation,
            V::SFColor(_) => FieldType::SFColor,
            V::SFString(_) => FieldType::SFString,
            V::SFImage(_) => FieldType::SFImage,
            V::SFNode(_) => FieldType::SFNode,
            V::MFBool(_) => FieldType::MFBool,
            V::MFInt32(_) => FieldType::MFInt32,
            V::MFFloat(_) => FieldType::MFFloat,
            V::MFDouble(_) => FieldType::MFDouble,
            V::MFTime(_) => FieldType::MFTime,
            V::MFVec2f(_) => FieldType::MFVec2f,
            V::MFVec3f(_) => FieldType::MFVec3f,
            V::MFRotation(_) => FieldType::MFRotation,
            V::MFColor(_) => FieldType::MFColor,
            V::MFString(_) => FieldType::MFString,
            V::MFNode(_) => FieldType::MFNode,
            V::Is { .. } | V::Generic(_) => return None,
        })
    }

    /// The value as a boolean (`SFBool`).
    pub fn as_bool(&self) -> Option<bool> {
        match self {
            FieldValue::SFBool(b) => Some(*b),
            FieldValue::Generic(a) if a.len() == 1 => match a[0] {
                Atom::Bool(b) => Some(b),
                _ => None,
            },
            _ => None,
        }
    }

    /// The value as an integer (`SFInt32`).
    pub fn as_i32(&self) -> Option<i32> {
        match self {
            FieldValue::SFInt32(v) => Some(*v),
            _ => None,
        }
    }

    /// The value as a number (`SFFloat`, `SFDouble`, `SFTime`, or an `SFInt32` widened).
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            FieldValue::SFFloat(v) | FieldValue::SFDouble(v) | FieldValue::SFTime(v) => Some(*v),
            FieldValue::SFInt32(v) => Some(f64::from(*v)),
            _ => None,
        }
    }

    /// The value as a 2-vector (`SFVec2f`).
    pub fn as_vec2(&self) -> Option<DVec2> {
        match self {
            FieldValue::SFVec2f(v) => Some(*v),
            _ => None,
        }
    }

    /// The value as a 3-vector (`SFVec3f` or `SFColor`).
    pub fn as_vec3(&self) -> Option<DVec3> {
        match self {
            FieldValue::SFVec3f(v) | FieldValue::SFColor(v) => Some(*v),
            _ => None,
        }
    }

    /// The value as a rotation (`SFRotation`: axis x y z, angle).
    pub fn as_rotation(&self) -> Option<[f64; 4]> {
        match self {
            FieldValue::SFRotation(v) => Some(*v),
            _ => None,
        }
    }

    /// The value as a string (`SFString`).
    pub fn as_str(&self) -> Option<&str> {
        match self {
            FieldValue::SFString(s) => Some(s),
            _ => None,
        }
    }

    /// The value as strings (`MFString`, or an `SFString` as a list of one).
    pub fn as_strings(&self) -> Option<Vec<&str>> {
        match self {
            FieldValue::MFString(v) => Some(v.iter().map(String::as_str).collect()),
            FieldValue::SFString(s) => Some(vec![s.as_str()]),
            _ => None,
        }
    }

    /// The value as integers (`MFInt32`).
    pub fn as_i32s(&self) -> Option<&[i32]> {
        match self {
            FieldValue::MFInt32(v) => Some(v),
            _ => None,
        }
    }

    /// The value as numbers (`MFFloat`, `MFDouble`, `MFTime`).
    pub fn as_f64s(&self) -> Option<&[f64]> {
        match self {
            FieldValue::MFFloat(v) | FieldValue::MFDouble(v) | FieldValue::MFTime(v) => Some(v),
            _ => None,
        }
    }

    /// The value as 2-vectors (`MFVec2f`).
    pub fn as_vec2s(&self) -> Option<&[DVec2]> {
        match self {
            FieldValue::MFVec2f(v) => Some(v),
            _ => None,
        }
    }

    /// The value as 3-vectors (`MFVec3f` or `MFColor`).
    pub fn as_vec3s(&self) -> Option<&[DVec3]> {
        match self {
            FieldValue::MFVec3f(v) | FieldValue::MFColor(v) => Some(v),
            _ => None,
        }
    }

    /// The node of an `SFNode` value (`None` for `NULL` or another type).
    pub fn as_node(&self) -> Option<NodeRef> {
        match self {
            FieldValue::SFNode(n) => *n,
            _ => None,
        }
    }

    /// The nodes of an `MFNode` value (an `SFNode` gives zero or one).
    pub fn as_nodes(&self) -> &[NodeRef] {
        match self {
            FieldValue::MFNode(v) => v,
            FieldValue::SFNode(Some(n)) => std::slice::from_ref(n),
            _ => &[],
        }
    }

    /// Every node this value refers to, in order.
    pub fn node_refs(&self) -> &[NodeRef] {
        self.as_nodes()
    }
}

/// One field as written in a node body.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// The field name.
    pub name: String,
    /// Where the name is written.
    pub name_span: Span,
    /// The value.
    pub value: FieldValue,
    /// Where the value is written.
    pub value_span: Span,
}

/// How an interface field of a PROTO (or a built-in node) may be used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Access {
    /// `field`: set in the file only.
    Field,
    /// `exposedField`: a field that is also an event in and out.
    ExposedField,
    /// `eventIn`: receives events only; no value in the file.
    EventIn,
    /// `eventOut`: sends events only; no value in the file.
    EventOut,
}

impl Access {
    /// The VRML keyword.
    pub fn keyword(self) -> &'static str {
        match self {
            Access::Field => "field",
            Access::ExposedField => "exposedField",
            Access::EventIn => "eventIn",
            Access::EventOut => "eventOut",
        }
    }

    /// True when a value may be written for it in a node body.
    pub fn has_value(self) -> bool {
        matches!(self, Access::Field | Access::ExposedField)
    }
}

/// One declared field or event of a PROTO, EXTERNPROTO, Script or built-in node.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldDecl {
    /// field / exposedField / eventIn / eventOut.
    pub access: Access,
    /// Its type.
    pub ty: FieldType,
    /// Its name.
    pub name: String,
    /// Where the name is written (empty for built-in tables).
    pub name_span: Span,
    /// The default value (fields and exposedFields of a PROTO or built-in; `None` for events
    /// and for EXTERNPROTO interfaces).
    pub default: Option<FieldValue>,
}

/// The rendering-relevant result of instantiating a PROTO.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProtoInstance {
    /// Index into [`Document::protos`].
    pub decl: usize,
    /// The copy of the PROTO body's first node with every `IS` replaced by the instance's
    /// value (or the interface default); `None` for EXTERNPROTOs (not resolved) and for
    /// PROTOs with an empty body.
    pub expansion: Option<NodeRef>,
}

/// A node as written.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// The node type (`Transform`, or a PROTO name).
    pub type_name: String,
    /// Where the type name is written.
    pub type_span: Span,
    /// The DEF name, if any.
    pub def_name: Option<String>,
    /// Where the DEF name is written.
    pub def_span: Option<Span>,
    /// From the type name (or `DEF`) to the closing brace.
    pub span: Span,
    /// The fields written in the body, in order (defaults are not filled in; see
    /// [`Document::field`]).
    pub fields: Vec<Field>,
    /// Fields written in the body whose value did not parse (an error was reported for each);
    /// they are not in `fields`, and what depends on them (indices into a failed `point`) is
    /// not checked again.
    pub failed_fields: Vec<String>,
    /// When the type is a PROTO or EXTERNPROTO: which one, and its expansion.
    pub proto: Option<ProtoInstance>,
    /// For nodes that are part of a PROTO body (templates, not part of the scene): the index of
    /// that PROTO in [`Document::protos`].
    pub template_of: Option<usize>,
}

impl Node {
    /// The field written with this name.
    pub fn field(&self, name: &str) -> Option<&Field> {
        self.fields.iter().find(|f| f.name == name)
    }

    /// The value written for this field.
    pub fn value(&self, name: &str) -> Option<&FieldValue> {
        self.field(name).map(|f| &f.value)
    }

    /// Whether this field was written with a value that did not parse.
    pub fn field_failed(&self, name: &str) -> bool {
        self.failed_fields.iter().any(|f| f == name)
    }
}

/// A `PROTO` or `EXTERNPROTO` declaration.
#[derive(Debug, Clone, PartialEq)]
pub struct ProtoDecl {
    /// Its name.
    pub name: String,
    /// Where the name is written.
    pub name_span: Span,
    /// The whole declaration.
    pub span: Span,
    /// True for `EXTERNPROTO`.
    pub external: bool,
    /// The interface, in order.
    pub interface: Vec<FieldDecl>,
    /// The body's top-level nodes (templates; empty for EXTERNPROTO).
    pub body: Vec<NodeRef>,
    /// The URLs of an EXTERNPROTO.
    pub urls: Vec<String>,
}

impl ProtoDecl {
    /// The interface declaration named `name`.
    pub fn decl(&self, name: &str) -> Option<&FieldDecl> {
        self.interface.iter().find(|d| d.name == name)
    }
}

/// A `ROUTE from.field TO to.field` statement (kept, but not executed).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Route {
    /// Source node DEF name.
    pub from_node: String,
    /// Source eventOut.
    pub from_field: String,
    /// Destination node DEF name.
    pub to_node: String,
    /// Destination eventIn.
    pub to_field: String,
    /// The whole statement.
    pub span: Span,
}

/// A parsed VRML97 file.
#[derive(Debug, Clone, PartialEq)]
pub struct Document {
    /// The file it was parsed from.
    pub file: FileId,
    /// Every node, including PROTO body templates and expansions.
    pub nodes: Vec<Node>,
    /// The top-level nodes in file order.
    pub roots: Vec<NodeRef>,
    /// Every PROTO and EXTERNPROTO declaration in file order (including nested ones).
    pub protos: Vec<ProtoDecl>,
    /// ROUTE statements.
    pub routes: Vec<Route>,
    /// DEF names of the top-level scope, with the node each names last, sorted by name.
    pub defs: Vec<(String, NodeId)>,
}

impl Document {
    /// An empty document for `file`.
    pub fn new(file: FileId) -> Document {
        Document {
            file,
            nodes: Vec::new(),
            roots: Vec::new(),
            protos: Vec::new(),
            routes: Vec::new(),
            defs: Vec::new(),
        }
    }

    /// The node with this id.
    ///
    /// # Panics
    /// When `id` is not from this document.
    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id.0 as usize]
    }

    /// The node with this id, or `None` when the id is not from this document.
    pub fn get(&self, id: NodeId) -> Option<&Node> {
        self.nodes.get(id.0 as usize)
    }

    /// The node a DEF name of the top-level scope names.
    pub fn find_def(&self, name: &str) -> Option<NodeId> {
        self.defs
            .binary_search_by(|(n, _)| n.as_str().cmp(name))
            .ok()
            .map(|i| self.defs[i].1)
    }

    /// The PROTO declaration of an instance node.
    pub fn proto_of(&self, node: &Node) -> Option<&ProtoDecl> {
        node.proto.and_then(|p| self.protos.get(p.decl))
    }

    /// A field's value: as written, else the PROTO interface default, else the built-in
    /// default of the node type (see [`super::fields`]). `None` for unknown fields.
    pub fn field<'d>(&'d self, node: &'d Node, name: &str) -> Option<&'d FieldValue> {
        if let Some(v) = node.value(name) {
            return Some(v);
        }
        if let Some(p) = self.proto_of(node)
            && let Some(d) = p.decl(name)
            && let Some(v) = &d.default
        {
            return Some(v);
        }
        super::fields::builtin(&node.type_name)
            .and_then(|spec| spec.decl(name))
            .and_then(|d| d.default.as_ref())
    }

    /// Every node reachable from the roots (following expansions of PROTO instances as well as
    /// the instance's own node fields), each once, in depth-first file order.
    pub fn reachable(&self) -> Vec<NodeId> {
        let mut seen = vec![false; self.nodes.len()];
        let mut out = Vec::new();
        let mut stack: Vec<NodeId> = self.roots.iter().rev().map(|r| r.id).collect();
        while let Some(id) = stack.pop() {
            let Some(node) = self.get(id) else { continue };
            if std::mem::replace(&mut seen[id.0 as usize], true) {
                continue;
            }
            out.push(id);
            let mut next: Vec<NodeId> = Vec::new();
            for f in &node.fields {
                next.extend(f.value.node_refs().iter().map(|r| r.id));
            }
            if let Some(ProtoInstance {
                expansion: Some(e), ..
            }) = node.proto
            {
                next.push(e.id);
            }
            stack.extend(next.into_iter().rev());
        }
        out
    }
}
