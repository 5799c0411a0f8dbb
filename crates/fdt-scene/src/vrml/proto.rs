//! PROTO and EXTERNPROTO declarations, and the expansion of PROTO instances.
//!
//! A PROTO body is parsed once, into *template* nodes (marked with [`Node::template_of`]). An
//! instance is parsed with the field types of the PROTO interface and then expanded: the
//! body's first node is copied, every `IS` is replaced by the value the instance gives (or the
//! interface default), and `DEF`/`USE` inside the body are re-linked to the copies. Instances
//! inside a body are expanded when the body is parsed, and their copies are templates of the
//! enclosing PROTO, so the enclosing expansion copies them again with its own `IS` values:
//! nesting works to any depth without a separate pass.

use super::ast::*;
use super::lexer::{TokKind, Token};
use super::parser::{MAX_DEPTH, Parser, Scope, Spec};
use fdt_diag::Diagnostic;
use std::collections::BTreeMap;

impl Parser<'_> {
    /// `PROTO name [ interface ] { body }` (the keyword is consumed).
    pub(super) fn proto(&mut self, kw: Token) {
        let Some((name, name_tok)) = self.proto_name() else {
            return;
        };
        let interface = self.interface(false);
        let decl = self.doc.protos.len();
        self.doc.protos.push(ProtoDecl {
            name: name.clone(),
            name_span: self.tspan(name_tok),
            span: self.tspan(kw),
            external: false,
            interface,
            body: Vec::new(),
            urls: Vec::new(),
        });
        let lb = self.lx.peek();
        if lb.kind != TokKind::LBrace {
            self.unexpected_tok(lb, "`{` starting the PROTO body");
            self.register_proto(name, decl);
            return;
        }
        if self.depth >= MAX_DEPTH {
            let d = Diagnostic::error(format!("PROTOs are nested more than {MAX_DEPTH} deep"))
                .with_code("vrml::too-deep")
                .with_label(self.file, self.tspan(name_tok), "too deep");
            self.error(d);
            self.skip_group();
            return;
        }
        self.lx.next_token();
        let outer = self.template_of.replace(decl);
        self.scopes.push(Scope::default());
        self.depth += 1;
        let mut body = Vec::new();
        self.statements(false, &mut body);
        self.depth -= 1;
        self.scopes.pop();
        self.template_of = outer;
        let t = self.lx.peek();
        if t.kind == TokKind::RBrace {
            self.lx.next_token();
        } else {
            let d = Diagnostic::error(format!("unclosed `{{` of the body of PROTO `{name}`"))
                .with_code("vrml::unclosed")
                .with_label(self.file, self.tspan(t), "the file ends here")
                .with_label(self.file, self.tspan(lb), "this `{` is never closed")
                .with_help("add the missing `}`");
            self.error(d);
        }
        if body.is_empty() {
            let d = Diagnostic::warning(format!("PROTO `{name}` has an empty body"))
                .with_code("vrml::empty-proto")
                .with_label(
                    self.file,
                    self.tspan(name_tok),
                    "instances of it display nothing",
                )
                .with_help("a PROTO body needs at least one node (VRML97 §4.8.3)");
            self.warn(d);
        }
        let end = self.lx.pos();
        if let Some(p) = self.doc.protos.get_mut(decl) {
            p.body = body;
            p.span = fdt_diag::Span::new(kw.start, end);
        }
        self.register_proto(name, decl);
    }

    /// `EXTERNPROTO name [ interface without values ] urls` (the keyword is consumed).
    pub(super) fn externproto(&mut self, kw: Token) {
        let Some((name, name_tok)) = self.proto_name() else {
            return;
        };
        let interface = self.interface(true);
        let urls = match self.value(FieldType::MFString, Spec::Unknown, "url", "EXTERNPROTO") {
            Some(FieldValue::MFString(v)) => v,
            _ => Vec::new(),
        };
        let decl = self.doc.protos.len();
        let end = self.lx.pos();
        self.doc.protos.push(ProtoDecl {
            name: name.clone(),
            name_span: self.tspan(name_tok),
            span: fdt_diag::Span::new(kw.start, end),
            external: true,
            interface,
            body: Vec::new(),
            urls,
        });
        self.register_proto(name, decl);
    }

    fn unexpected_tok(&mut self, t: Token, what: &str) {
        let d = Diagnostic::error(format!("expected {what}, found {}", self.describe(t)))
            .with_code("vrml::syntax")
            .with_label(self.file, self.tspan(t), format!("expected {what}"));
        self.error(d);
    }

    fn proto_name(&mut self) -> Option<(String, Token)> {
        let t = self.lx.peek();
        if t.kind != TokKind::Ident {
            self.unexpected_tok(t, "a PROTO name");
            return None;
        }
        self.lx.next_token();
        Some((self.lx.text(t).to_string(), t))
    }

    fn register_proto(&mut self, name: String, decl: usize) {
        let span = self.doc.protos.get(decl).map(|p| p.name_span);
        if let Some(b) = super::fields::builtin(&name)
            && !super::fields::MPEG4_FACE_NODES.contains(&b.name.as_str())
            && let Some(span) = span
        {
            let d = Diagnostic::warning(format!("PROTO `{name}` hides the built-in node `{name}`"))
                .with_code("vrml::proto-shadows")
                .with_label(self.file, span, "same name as a VRML97 node")
                .with_help("rename the PROTO");
            self.warn(d);
        }
        if let Some(scope) = self.scopes.last_mut() {
            scope.protos.insert(name, decl);
        }
    }

    /// Expands instance `inst` of PROTO `decl`: a copy of the body's first node.
    ///
    /// Iterative (no recursion, whatever the depth): the template nodes reachable from the
    /// body's first node are put in post-order, then copied children first, so every reference
    /// between templates can be re-linked to an existing copy.
    pub(super) fn expand(&mut self, decl: usize, inst: NodeId) -> Option<NodeRef> {
        let first = self.doc.protos.get(decl)?.body.first().copied()?;
        let inst_fields = self.doc.nodes.get(inst.0 as usize)?.fields.clone();
        let order = self.template_post_order(first.id, decl);
        let mut map: BTreeMap<NodeId, NodeId> = BTreeMap::new();
        for id in order {
            let node = self.doc.nodes.get(id.0 as usize)?.clone();
            let remap = |r: NodeRef, map: &BTreeMap<NodeId, NodeId>| match map.get(&r.id) {
                Some(&n) => NodeRef { id: n, ..r },
                None => r,
            };
            let mut fields = Vec::with_capacity(node.fields.len());
            for f in node.fields {
                let value = match f.value {
                    FieldValue::Is { ref name, .. } => {
                        match self.substitute(decl, name, &inst_fields) {
                            Some(v) => v,
                            None => continue, // an event, or an EXTERNPROTO field without value
                        }
                    }
                    FieldValue::SFNode(Some(r)) => FieldValue::SFNode(Some(remap(r, &map))),
                    FieldValue::MFNode(rs) => {
                        FieldValue::MFNode(rs.into_iter().map(|r| remap(r, &map)).collect())
                    }
                    v => v,
                };
                fields.push(Field { value, ..f });
            }
            let proto = node.proto.map(|p| ProtoInstance {
                decl: p.decl,
                expansion: p.expansion.map(|e| remap(e, &map)),
            });
            let copy = Node {
                fields,
                proto,
                template_of: self.template_of,
                ..node
            };
            let new = self.push_node(copy)?;
            map.insert(id, new);
        }
        map.get(&first.id).map(|&id| NodeRef { id, use_span: None })
    }

    /// The templates of PROTO `decl` reachable from `root`, each once, children before parents.
    fn template_post_order(&self, root: NodeId, decl: usize) -> Vec<NodeId> {
        let is_template = |id: NodeId| {
            self.doc
                .nodes
                .get(id.0 as usize)
                .is_some_and(|n| n.template_of == Some(decl))
        };
        let mut order = Vec::new();
        let mut seen = std::collections::BTreeSet::new();
        let mut stack = vec![(root, false)];
        while let Some((id, children_done)) = stack.pop() {
            if children_done {
                order.push(id);
                continue;
            }
            if !is_template(id) || !seen.insert(id) {
                continue;
            }
            stack.push((id, true));
            let Some(node) = self.doc.nodes.get(id.0 as usize) else {
                continue;
            };
            let refs = node
                .fields
                .iter()
                .flat_map(|f| f.value.node_refs().iter().map(|r| r.id))
                .chain(node.proto.and_then(|p| p.expansion).map(|e| e.id));
            for r in refs {
                if !seen.contains(&r) {
                    stack.push((r, false));
                }
            }
        }
        order
    }

    fn substitute(&self, decl: usize, name: &str, inst: &[Field]) -> Option<FieldValue> {
        if let Some(f) = inst.iter().find(|f| f.name == name) {
            return Some(f.value.clone());
        }
        self.doc
            .protos
            .get(decl)
            .and_then(|p| p.decl(name))
            .and_then(|d| d.default.clone())
    }
}
