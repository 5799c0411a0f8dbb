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
                .with_label(self.file, self.tspan(name_tok), "instances of it display nothing")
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
    pub(super) fn expand(&mut self, decl: usize, inst: NodeId) -> Option<NodeRef> {
        let first = self.doc.protos.get(decl)?.body.first().copied()?;
        let inst_fields = self.doc.nodes.get(inst.0 as usize)?.fields.clone();
        let mut map = BTreeMap::new();
        let id = self.copy_template(first.id, decl, &inst_fields, &mut map, 0)?;
        Some(NodeRef { id, use_span: None })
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

    fn copy_template(
        &mut self,
        id: NodeId,
        decl: usize,
        inst: &[Field],
        map: &mut BTreeMap<NodeId, NodeId>,
        depth: usize,
    ) -> Option<NodeId> {
        if let Some(&n) = map.get(&id) {
            return Some(n);
        }
        if depth > 4 * MAX_DEPTH {
            return None;
        }
        let node = self.doc.nodes.get(id.0 as usize)?.clone();
        let mut fields = Vec::with_capacity(node.fields.len());
        for f in node.fields {
            let value = match f.value {
                FieldValue::Is { ref name, .. } => match self.substitute(decl, name, inst) {
                    Some(v) => v,
                    None => continue,
                },
                v => v,
            };
            let value = self.copy_refs(value, decl, inst, map, depth)?;
            fields.push(Field { value, ..f });
        }
        let proto = match node.proto {
            Some(p) => Some(ProtoInstance {
                decl: p.decl,
                expansion: match p.expansion {
                    Some(e) => Some(self.copy_ref(e, decl, inst, map, depth)?),
                    None => None,
                },
            }),
            None => None,
        };
        let copy = Node {
            fields,
            proto,
            template_of: self.template_of,
            ..node
        };
        let new = self.push_node(copy)?;
        map.insert(id, new);
        Some(new)
    }

    fn copy_ref(
        &mut self,
        r: NodeRef,
        decl: usize,
        inst: &[Field],
        map: &mut BTreeMap<NodeId, NodeId>,
        depth: usize,
    ) -> Option<NodeRef> {
        let is_template = self
            .doc
            .nodes
            .get(r.id.0 as usize)
            .is_some_and(|n| n.template_of == Some(decl));
        if !is_template {
            return Some(r);
        }
        let id = self.copy_template(r.id, decl, inst, map, depth + 1)?;
        Some(NodeRef { id, ..r })
    }

    fn copy_refs(
        &mut self,
        v: FieldValue,
        decl: usize,
        inst: &[Field],
        map: &mut BTreeMap<NodeId, NodeId>,
        depth: usize,
    ) -> Option<FieldValue> {
        Some(match v {
            FieldValue::SFNode(Some(r)) => {
                FieldValue::SFNode(Some(self.copy_ref(r, decl, inst, map, depth)?))
            }
            FieldValue::MFNode(rs) => {
                let mut out = Vec::with_capacity(rs.len());
                for r in rs {
                    out.push(self.copy_ref(r, decl, inst, map, depth)?);
                }
                FieldValue::MFNode(out)
            }
            v => v,
        })
    }
}
