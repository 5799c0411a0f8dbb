//! Recursive-descent parser of the VRML97 classic encoding into a [`Document`].
//!
//! Field values are parsed by the type the node's table (or PROTO interface) declares, so every
//! value comes out typed. Errors never stop the parser: each is recorded with a span and a hint,
//! and the parser *recovers* by skipping to the next token that can start a field of the current
//! node (or its closing `}`), to the closing `]` of a broken array, or to the next statement.
//! Nesting is bounded by [`MAX_DEPTH`] so that hostile input cannot overflow the stack, the
//! number of errors by [`MAX_ERRORS`], and PROTO expansion by [`MAX_NODES`].

use super::ast::*;
use super::fields::{self, NodeSpec};
use super::lexer::{Lexer, TokKind, Token, parse_float, parse_int, unescape};
use fdt_diag::{Diagnostic, Diagnostics, FileId, Span};
use glam::{DVec2, DVec3};
use std::collections::BTreeMap;

/// Deepest node nesting accepted (each node inside a field of another counts one level).
pub const MAX_DEPTH: usize = 100;
/// After this many errors the parser stops and says so.
pub const MAX_ERRORS: usize = 100;
/// Upper bound on nodes in one document (guards against exponential PROTO expansion).
pub const MAX_NODES: usize = 500_000;

/// How the parser knows a node type's fields.
#[derive(Clone, Copy)]
pub(super) enum Spec {
    Builtin(&'static NodeSpec),
    Proto(usize),
    Unknown,
}

/// One DEF/PROTO name scope: the file, or one PROTO body.
#[derive(Default)]
pub(super) struct Scope {
    pub(super) defs: BTreeMap<String, NodeId>,
    pub(super) protos: BTreeMap<String, usize>,
}

/// The parser state. Its methods are split between this file (statements, nodes, fields and
/// values) and `proto.rs` (PROTO/EXTERNPROTO declarations and expansion).
pub(super) struct Parser<'a> {
    pub(super) lx: Lexer<'a>,
    pub(super) file: FileId,
    pub(super) diags: Diagnostics,
    pub(super) doc: Document,
    pub(super) scopes: Vec<Scope>,
    pub(super) depth: usize,
    pub(super) errors: usize,
    pub(super) aborted: bool,
    /// The PROTO whose body is being parsed (innermost).
    pub(super) template_of: Option<usize>,
    /// While parsing the built-in tables: no header, no built-in look-ups.
    table_mode: bool,
}

/// Parses a VRML97 file's text. See the [module docs](super) for what is accepted.
pub fn parse(text: &str, file: FileId) -> (Document, Diagnostics) {
    let mut p = Parser::new(text, file, false);
    p.header();
    let mut roots = Vec::new();
    p.statements(true, &mut roots);
    p.doc.roots = roots;
    p.finish()
}

/// Reads the built-in table text (`Name [ interface ]` repeated) into node specs.
pub(super) fn parse_interface_table(text: &str) -> Vec<NodeSpec> {
    let mut p = Parser::new(text, FileId(usize::MAX), true);
    let mut out = Vec::new();
    loop {
        let t = p.lx.next_token();
        if t.kind != TokKind::Ident {
            break;
        }
        let name = p.lx.text(t).to_string();
        let fields = p.interface(false);
        out.push(NodeSpec { name, fields });
    }
    debug_assert!(p.diags.is_empty(), "{:?}", p.diags);
    out
}

fn is_keyword(s: &str) -> bool {
    matches!(
        s,
        "DEF"
            | "USE"
            | "PROTO"
            | "EXTERNPROTO"
            | "IS"
            | "ROUTE"
            | "TO"
            | "NULL"
            | "TRUE"
            | "FALSE"
            | "field"
            | "exposedField"
            | "eventIn"
            | "eventOut"
    )
}

/// The candidate closest to `word`, if it is close enough to be a likely typo (edit distance
/// at most a third of the word's length, as rustc suggests names; case differences are free).
pub(super) fn nearest<'c>(
    word: &str,
    candidates: impl Iterator<Item = &'c str>,
) -> Option<&'c str> {
    let w = word.to_ascii_lowercase();
    let limit = (word.chars().count() / 3).max(1);
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        let d = strsim::levenshtein(&w, &c.to_ascii_lowercase());
        if d <= limit && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}

impl<'a> Parser<'a> {
    fn new(text: &'a str, file: FileId, table_mode: bool) -> Parser<'a> {
        Parser {
            lx: Lexer::new(text),
            file,
            diags: Diagnostics::new(),
            doc: Document::new(file),
            scopes: vec![Scope::default()],
            depth: 0,
            errors: 0,
            aborted: false,
            template_of: None,
            table_mode,
        }
    }

    fn finish(mut self) -> (Document, Diagnostics) {
        if let Some(scope) = self.scopes.first() {
            self.doc.defs = scope.defs.iter().map(|(k, v)| (k.clone(), *v)).collect();
        }
        (self.doc, self.diags)
    }

    // ----- diagnostics -------------------------------------------------------------------

    pub(super) fn span(&self, start: usize, end: usize) -> Span {
        Span::new(start, end)
    }

    pub(super) fn tspan(&self, t: Token) -> Span {
        Span::new(t.start, t.end)
    }

    /// Records an error; after [`MAX_ERRORS`] stops the parse (jumps to the end of input).
    pub(super) fn error(&mut self, d: Diagnostic) {
        if self.aborted {
            return;
        }
        self.errors += 1;
        self.diags.push(d);
        if self.errors >= MAX_ERRORS {
            let end = self.lx.src().len();
            self.diags.push(
                Diagnostic::error(format!("too many errors ({MAX_ERRORS}); parsing stopped"))
                    .with_code("vrml::too-many-errors")
                    .with_label(self.file, Span::new(end, end), "stopped before here")
                    .with_help("fix the errors above and run again"),
            );
            self.abort();
        }
    }

    pub(super) fn abort(&mut self) {
        self.aborted = true;
        let end = self.lx.src().len();
        self.lx.set_pos(end);
    }

    pub(super) fn warn(&mut self, d: Diagnostic) {
        if !self.aborted {
            self.diags.push(d);
        }
    }

    /// A short description of a token for messages.
    pub(super) fn describe(&self, t: Token) -> String {
        match t.kind {
            TokKind::Eof => "the end of the file".to_string(),
            TokKind::UnterminatedStr => "an unterminated string".to_string(),
            _ => {
                let s = self.lx.text(t);
                let s: String = s.chars().take(30).collect();
                format!("`{s}`")
            }
        }
    }

    fn unexpected(&mut self, t: Token, expected: &str, help: Option<String>) {
        let mut d = Diagnostic::error(format!("expected {expected}, found {}", self.describe(t)))
            .with_code("vrml::syntax")
            .with_label(self.file, self.tspan(t), format!("expected {expected}"));
        if let Some(h) = help {
            d = d.with_help(h);
        }
        self.error(d);
    }

    // ----- header and statements -----------------------------------------------------------

    fn header(&mut self) {
        let src = self.lx.src();
        let mut start = 0;
        if src.starts_with(&[0xEF, 0xBB, 0xBF]) {
            start = 3;
            self.lx.set_pos(3);
        }
        let rest = &src[start..];
        let line_end = rest
            .iter()
            .position(|&b| b == b'\n' || b == b'\r')
            .unwrap_or(rest.len());
        let line = std::str::from_utf8(&rest[..line_end]).unwrap_or("");
        let span = Span::new(start, start + line_end);
        if let Some(rest) = line.strip_prefix("#VRML V2.0") {
            if !rest.trim_start().starts_with("utf8") {
                self.warn(
                    Diagnostic::warning("the VRML header does not say `utf8`")
                        .with_code("vrml::header")
                        .with_label(self.file, span, "header")
                        .with_help("write `#VRML V2.0 utf8` as the first line"),
                );
            }
        } else if line.starts_with("#VRML V1.0") || line.starts_with("#Inventor") {
            self.error(
                Diagnostic::error("VRML 1.0 / Open Inventor files are not supported")
                    .with_code("vrml::version")
                    .with_label(self.file, span, "VRML 1.0 header")
                    .with_help("convert the file to VRML97 (VRML 2.0), e.g. with `tovrmlx3d`"),
            );
            self.abort();
        } else if line.starts_with("#X3D") {
            self.warn(
                Diagnostic::warning("this is an X3D classic-encoding file; it is read as VRML97")
                    .with_code("vrml::header")
                    .with_label(self.file, span, "X3D header")
                    .with_note("X3D-only nodes and fields are reported as unknown"),
            );
        } else {
            self.warn(
                Diagnostic::warning("missing `#VRML V2.0 utf8` header")
                    .with_code("vrml::header")
                    .with_label(
                        self.file,
                        Span::new(start, start),
                        "expected the header here",
                    )
                    .with_help("start the file with the line `#VRML V2.0 utf8`"),
            );
        }
    }

    /// Parses statements (nodes, PROTO, EXTERNPROTO, ROUTE) up to the end of input or, when not
    /// `top`, up to (not including) a `}`.
    pub(super) fn statements(&mut self, top: bool, out: &mut Vec<NodeRef>) {
        loop {
            let t = self.lx.peek();
            match t.kind {
                TokKind::Eof => return,
                TokKind::RBrace if !top => return,
                TokKind::Ident => {
                    if !self.statement_keyword(t)
                        && let Some(r) = self.node_statement()
                    {
                        out.push(r);
                    }
                }
                _ => {
                    self.lx.next_token();
                    let what = if top {
                        "a node, PROTO or ROUTE"
                    } else {
                        "a node or `}` ending the PROTO body"
                    };
                    let help = match t.kind {
                        TokKind::RBrace | TokKind::RBracket => {
                            Some("this closes nothing: remove it, or look for a missing opening bracket above".to_string())
                        }
                        _ => None,
                    };
                    self.unexpected(t, what, help);
                    self.skip_to_statement();
                }
            }
        }
    }

    /// Handles PROTO, EXTERNPROTO and ROUTE; returns false when `t` starts none of them.
    fn statement_keyword(&mut self, t: Token) -> bool {
        match self.lx.text(t) {
            "PROTO" => {
                self.lx.next_token();
                self.proto(t);
                true
            }
            "EXTERNPROTO" => {
                self.lx.next_token();
                self.externproto(t);
                true
            }
            "ROUTE" => {
                self.lx.next_token();
                self.route(t);
                true
            }
            _ => false,
        }
    }

    /// After a broken statement: skips to an identifier at bracket depth 0 (skipping whole
    /// bracketed groups).
    fn skip_to_statement(&mut self) {
        loop {
            let t = self.lx.peek();
            match t.kind {
                TokKind::Eof | TokKind::Ident => return,
                TokKind::LBrace | TokKind::LBracket => self.skip_group(),
                _ => {
                    self.lx.next_token();
                }
            }
        }
    }

    /// Skips a bracketed group starting at the next token (`{…}` or `[…]`), nesting included.
    pub(super) fn skip_group(&mut self) {
        let mut depth = 0usize;
        loop {
            let t = self.lx.next_token();
            match t.kind {
                TokKind::LBrace | TokKind::LBracket => depth += 1,
                TokKind::RBrace | TokKind::RBracket => {
                    depth = depth.saturating_sub(1);
                    if depth == 0 {
                        return;
                    }
                }
                TokKind::Eof => return,
                _ => {
                    if depth == 0 {
                        return;
                    }
                }
            }
        }
    }

    /// After a broken ROUTE: skips what is left of it (names, dots and `TO`), stopping at a
    /// node (a name followed by `{`) or a keyword that starts a statement.
    fn skip_route_rest(&mut self) {
        for _ in 0..7 {
            let t = self.lx.peek();
            match t.kind {
                TokKind::Dot => {}
                TokKind::Ident => {
                    let s = self.lx.text(t);
                    let mut la = self.lx;
                    la.next_token();
                    if matches!(s, "DEF" | "USE" | "PROTO" | "EXTERNPROTO" | "ROUTE")
                        || la.peek().kind == TokKind::LBrace
                    {
                        return;
                    }
                }
                _ => return,
            }
            self.lx.next_token();
        }
    }

    fn route(&mut self, kw: Token) {
        if !self.route_inner(kw) {
            self.skip_route_rest();
        }
    }

    /// Parses the rest of a ROUTE; false after an error.
    fn route_inner(&mut self, kw: Token) -> bool {
        let mut parts: Vec<(String, Span)> = Vec::with_capacity(4);
        for i in 0..4 {
            if i == 2 {
                let t = self.lx.peek();
                if t.kind == TokKind::Ident && self.lx.text(t) == "TO" {
                    self.lx.next_token();
                } else {
                    self.unexpected(
                        t,
                        "`TO`",
                        Some("write `ROUTE node.eventOut TO node.eventIn`".into()),
                    );
                    return false;
                }
            }
            if i % 2 == 1 {
                let t = self.lx.peek();
                if t.kind != TokKind::Dot {
                    self.unexpected(
                        t,
                        "`.`",
                        Some("write `ROUTE node.eventOut TO node.eventIn`".into()),
                    );
                    return false;
                }
                self.lx.next_token();
            }
            let t = self.lx.peek();
            if t.kind != TokKind::Ident {
                self.unexpected(
                    t,
                    "a name",
                    Some("write `ROUTE node.eventOut TO node.eventIn`".into()),
                );
                return false;
            }
            self.lx.next_token();
            parts.push((self.lx.text(t).to_string(), self.tspan(t)));
        }
        let span = self.span(kw.start, self.lx.pos());
        for i in [0, 2] {
            let (name, nspan) = parts[i].clone();
            if self.lookup_def(&name).is_none() {
                self.warn(
                    Diagnostic::warning(format!(
                        "ROUTE names `{name}`, which is not DEF'd before it"
                    ))
                    .with_code("vrml::route")
                    .with_label(self.file, nspan, "unknown node")
                    .with_note("ROUTEs are ignored by fdt-build"),
                );
            }
        }
        let mut it = parts.into_iter().map(|p| p.0);
        let (a, b, c, d) = (
            it.next().unwrap_or_default(),
            it.next().unwrap_or_default(),
            it.next().unwrap_or_default(),
            it.next().unwrap_or_default(),
        );
        self.doc.routes.push(Route {
            from_node: a,
            from_field: b,
            to_node: c,
            to_field: d,
            span,
        });
        true
    }

    // ----- nodes ----------------------------------------------------------------------------

    pub(super) fn lookup_def(&self, name: &str) -> Option<NodeId> {
        self.scopes.last().and_then(|s| s.defs.get(name).copied())
    }

    fn lookup_proto(&self, name: &str) -> Option<usize> {
        self.scopes
            .iter()
            .rev()
            .find_map(|s| s.protos.get(name).copied())
    }

    fn spec_of(&self, type_name: &str) -> Spec {
        if let Some(p) = self.lookup_proto(type_name) {
            return Spec::Proto(p);
        }
        if self.table_mode {
            return Spec::Unknown;
        }
        match fields::builtin(type_name) {
            Some(s) => Spec::Builtin(s),
            None => Spec::Unknown,
        }
    }

    /// The declaration of `name` in a node type, including the events an exposedField implies
    /// (`set_x` and `x_changed` for exposedField `x`).
    fn spec_decl(&self, spec: Spec, name: &str) -> Option<(Access, FieldType)> {
        if let Some(d) = self.spec_decl_direct(spec, name) {
            return Some(d);
        }
        let implied = |base: &str, access: Access| match self.spec_decl_direct(spec, base) {
            Some((Access::ExposedField, ty)) => Some((access, ty)),
            _ => None,
        };
        if let Some(base) = name.strip_prefix("set_")
            && let Some(d) = implied(base, Access::EventIn)
        {
            return Some(d);
        }
        name.strip_suffix("_changed")
            .and_then(|base| implied(base, Access::EventOut))
    }

    fn spec_decl_direct(&self, spec: Spec, name: &str) -> Option<(Access, FieldType)> {
        match spec {
            Spec::Builtin(s) => s.decl(name).map(|d| (d.access, d.ty)),
            Spec::Proto(p) => self
                .doc
                .protos
                .get(p)
                .and_then(|d| d.decl(name))
                .map(|d| (d.access, d.ty)),
            Spec::Unknown => None,
        }
    }

    fn spec_names(&self, spec: Spec) -> Vec<String> {
        match spec {
            Spec::Builtin(s) => s.fields.iter().map(|d| d.name.clone()).collect(),
            Spec::Proto(p) => self
                .doc
                .protos
                .get(p)
                .map(|d| d.interface.iter().map(|f| f.name.clone()).collect())
                .unwrap_or_default(),
            Spec::Unknown => Vec::new(),
        }
    }

    /// `DEF name node | USE name | node` (the caller has checked for NULL).
    pub(super) fn node_statement(&mut self) -> Option<NodeRef> {
        let t = self.lx.next_token();
        if t.kind != TokKind::Ident {
            self.unexpected(t, "a node", None);
            return None;
        }
        match self.lx.text(t) {
            "DEF" => {
                let n = self.lx.peek();
                if n.kind != TokKind::Ident || is_keyword(self.lx.text(n)) {
                    self.unexpected(
                        n,
                        "a name after DEF",
                        Some("write `DEF name NodeType { … }`".into()),
                    );
                    return None;
                }
                self.lx.next_token();
                let name = self.lx.text(n).to_string();
                let ty = self.lx.next_token();
                if ty.kind != TokKind::Ident {
                    self.unexpected(
                        ty,
                        "a node type",
                        Some(format!("write `DEF {name} NodeType {{ … }}`")),
                    );
                    return None;
                }
                let r = self.node(ty, Some((name.clone(), self.tspan(n))), t.start)?;
                if let Some(scope) = self.scopes.last_mut() {
                    scope.defs.insert(name, r.id);
                }
                Some(r)
            }
            "USE" => {
                let n = self.lx.peek();
                if n.kind != TokKind::Ident {
                    self.unexpected(
                        n,
                        "a name after USE",
                        Some("write `USE name` with a name DEF'd earlier".into()),
                    );
                    return None;
                }
                self.lx.next_token();
                let name = self.lx.text(n);
                let span = self.span(t.start, n.end);
                match self.lookup_def(name) {
                    Some(id) => Some(NodeRef {
                        id,
                        use_span: Some(span),
                    }),
                    None => {
                        let scope_names: Vec<String> = self
                            .scopes
                            .last()
                            .map(|s| s.defs.keys().cloned().collect())
                            .unwrap_or_default();
                        let in_outer =
                            self.scopes.len() > 1 && self.scopes[0].defs.contains_key(name);
                        let help = if in_outer {
                            "a PROTO body cannot USE nodes DEF'd outside it; pass the node in through an interface field".to_string()
                        } else if let Some(s) =
                            nearest(name, scope_names.iter().map(String::as_str))
                        {
                            format!("did you mean `{s}`?")
                        } else {
                            "DEF the node (`DEF name Type { … }`) before its first USE".to_string()
                        };
                        let d = Diagnostic::error(format!(
                            "`USE {name}`: no node is DEF'd with this name"
                        ))
                        .with_code("vrml::undefined-use")
                        .with_label(self.file, span, "undefined name")
                        .with_help(help);
                        self.error(d);
                        None
                    }
                }
            }
            _ => self.node(t, None, t.start),
        }
    }

    /// A node body after its type name `ty`; `start` is where the statement (maybe `DEF`)
    /// started.
    fn node(&mut self, ty: Token, def: Option<(String, Span)>, start: usize) -> Option<NodeRef> {
        let type_name = self.lx.text(ty).to_string();
        if is_keyword(&type_name) {
            self.unexpected(ty, "a node type", None);
            return None;
        }
        let lb = self.lx.peek();
        if lb.kind != TokKind::LBrace {
            self.unexpected(
                lb,
                &format!("`{{` after the node type `{type_name}`"),
                Some(format!(
                    "a node is written `{type_name} {{ field value … }}`"
                )),
            );
            return None;
        }
        if self.depth >= MAX_DEPTH {
            let d = Diagnostic::error(format!("nodes are nested more than {MAX_DEPTH} deep"))
                .with_code("vrml::too-deep")
                .with_label(self.file, self.tspan(ty), "too deep")
                .with_help(
                    "flatten the scene graph; this node and everything inside it is skipped",
                );
            self.error(d);
            self.skip_group();
            return None;
        }
        self.lx.next_token();
        let spec = self.spec_of(&type_name);
        if let Spec::Unknown = spec {
            let protos: Vec<String> = self
                .scopes
                .iter()
                .flat_map(|s| s.protos.keys().cloned())
                .collect();
            let mut all: Vec<&str> = fields::builtin_names().collect();
            all.extend(protos.iter().map(String::as_str));
            let cand = nearest(&type_name, all.into_iter()).map(str::to_string);
            let mut d = Diagnostic::warning(format!("unknown node type `{type_name}`"))
                .with_code("vrml::unknown-node")
                .with_label(
                    self.file,
                    self.tspan(ty),
                    "not a VRML97 or MPEG-4 face node",
                )
                .with_note(
                    "its fields are read without type checks and it is not part of the scene",
                );
            d = match cand {
                Some(c) => d.with_help(format!("did you mean `{c}`?")),
                None => d.with_help("declare it with PROTO or EXTERNPROTO before use"),
            };
            self.warn(d);
        }
        let is_script = matches!(spec, Spec::Builtin(s) if s.name == "Script");
        self.depth += 1;
        let mut fields: Vec<Field> = Vec::new();
        let mut failed_fields: Vec<String> = Vec::new();
        let end;
        loop {
            let t = self.lx.peek();
            match t.kind {
                TokKind::RBrace => {
                    self.lx.next_token();
                    end = t.end;
                    break;
                }
                TokKind::Eof => {
                    let d = Diagnostic::error(format!("unclosed `{{` of `{type_name}`"))
                        .with_code("vrml::unclosed")
                        .with_label(self.file, self.tspan(t), "the file ends here")
                        .with_label(self.file, self.tspan(lb), "this `{` is never closed")
                        .with_help("add the missing `}`");
                    self.error(d);
                    end = t.end;
                    break;
                }
                TokKind::Ident => {
                    let text = self.lx.text(t);
                    if self.statement_keyword(t) {
                        continue;
                    }
                    if is_script
                        && matches!(text, "field" | "exposedField" | "eventIn" | "eventOut")
                    {
                        self.lx.next_token();
                        self.script_decl(t, &mut fields);
                        continue;
                    }
                    self.lx.next_token();
                    self.field(spec, &type_name, t, &mut fields, &mut failed_fields);
                }
                _ => {
                    self.lx.next_token();
                    let help = match t.kind {
                        TokKind::RBracket => Some("this `]` closes nothing: remove it, or look for a missing `[`".to_string()),
                        TokKind::Number | TokKind::Str => {
                            Some("a value needs a field name before it; check for a value with too many numbers".to_string())
                        }
                        _ => None,
                    };
                    self.unexpected(t, &format!("a field name of `{type_name}` or `}}`"), help);
                    self.recover_in_node(spec);
                }
            }
            if self.aborted {
                end = self.lx.pos();
                break;
            }
        }
        self.depth -= 1;
        let (def_name, def_span) = match def {
            Some((n, s)) => (Some(n), Some(s)),
            None => (None, None),
        };
        let node = Node {
            type_name,
            type_span: self.tspan(ty),
            def_name,
            def_span,
            span: self.span(start, end),
            fields,
            failed_fields,
            proto: None,
            template_of: self.template_of,
        };
        let id = self.push_node(node)?;
        if let Spec::Proto(decl) = spec {
            let expansion = self.expand(decl, id);
            if let Some(n) = self.doc.nodes.get_mut(id.0 as usize) {
                n.proto = Some(ProtoInstance { decl, expansion });
            }
        }
        Some(NodeRef { id, use_span: None })
    }

    /// Adds a node to the arena, or stops the parse when the document is too large.
    pub(super) fn push_node(&mut self, node: Node) -> Option<NodeId> {
        if self.doc.nodes.len() >= MAX_NODES {
            let d = Diagnostic::error(format!("the document has more than {MAX_NODES} nodes"))
                .with_code("vrml::too-large")
                .with_label(self.file, node.type_span, "limit reached here")
                .with_help("this usually means PROTOs that instantiate each other many times over");
            self.error(d);
            self.abort();
            return None;
        }
        let id = NodeId(self.doc.nodes.len() as u32);
        self.doc.nodes.push(node);
        Some(id)
    }

    /// After an error inside a node body: skips to the next field name of this node, a
    /// statement keyword, or the node's `}` (not consumed).
    pub(super) fn recover_in_node(&mut self, spec: Spec) {
        loop {
            let t = self.lx.peek();
            match t.kind {
                TokKind::Eof | TokKind::RBrace => return,
                TokKind::LBrace | TokKind::LBracket => self.skip_group(),
                TokKind::Ident => {
                    let text = self.lx.text(t);
                    if matches!(text, "ROUTE" | "PROTO" | "EXTERNPROTO") {
                        return;
                    }
                    let known = self.spec_decl(spec, text).is_some();
                    let mut after = self.lx;
                    after.next_token();
                    let next = after.peek().kind;
                    if known || (matches!(spec, Spec::Unknown) && next != TokKind::LBrace) {
                        return;
                    }
                    self.lx.next_token();
                    if next == TokKind::LBrace {
                        self.skip_group();
                    }
                }
                _ => {
                    self.lx.next_token();
                }
            }
        }
    }

    /// One `name value` or `name IS name` element of a node body; `name` is consumed.
    /// A field whose value fails to parse is recorded in `failed` (its error is reported here).
    fn field(
        &mut self,
        spec: Spec,
        type_name: &str,
        name: Token,
        fields: &mut Vec<Field>,
        failed: &mut Vec<String>,
    ) {
        let fname = self.lx.text(name);
        let decl = self.spec_decl(spec, fname);
        let nt = self.lx.peek();
        if nt.kind == TokKind::Ident && self.lx.text(nt) == "IS" {
            self.lx.next_token();
            self.is_field(spec, type_name, name, decl, fields);
            return;
        }
        let value_start = self.lx.peek().start;
        let value = match decl {
            Some((access, ty)) if access.has_value() => {
                match self.value(ty, spec, fname, type_name) {
                    Some(v) => v,
                    None => {
                        // A value given earlier is dropped too: the file meant this one.
                        fields.retain(|f| f.name != fname);
                        failed.push(fname.to_string());
                        self.recover_in_node(spec);
                        return;
                    }
                }
            }
            Some((access, ty)) => {
                let d = Diagnostic::error(format!(
                    "`{fname}` is an {} of `{type_name}`; it cannot be given a value",
                    access.keyword()
                ))
                .with_code("vrml::event-value")
                .with_label(
                    self.file,
                    self.tspan(name),
                    format!("{} {}", access.keyword(), ty.name()),
                )
                .with_help(
                    "events are connected with ROUTE (or IS inside a PROTO); remove this value",
                );
                self.error(d);
                self.generic_value();
                return;
            }
            None if matches!(spec, Spec::Unknown) => self.generic_value(),
            None => {
                let names = self.spec_names(spec);
                let help = match nearest(fname, names.iter().map(String::as_str)) {
                    Some(c) => format!("did you mean `{c}`?"),
                    None => {
                        let with_values: Vec<String> = match spec {
                            Spec::Builtin(s) => s
                                .fields
                                .iter()
                                .filter(|d| d.access.has_value())
                                .map(|d| d.name.clone())
                                .collect(),
                            _ => names.clone(),
                        };
                        format!(
                            "the fields of `{type_name}` are: {}",
                            with_values.join(", ")
                        )
                    }
                };
                let d = Diagnostic::error(format!("unknown field `{fname}` in `{type_name}`"))
                    .with_code("vrml::unknown-field")
                    .with_label(self.file, self.tspan(name), "unknown field")
                    .with_help(help);
                self.error(d);
                self.generic_value();
                return;
            }
        };
        let value_span = self.span(value_start.min(self.lx.pos()), self.lx.pos());
        let fname = fname.to_string();
        if let Some(prev) = fields.iter().position(|f| f.name == fname) {
            let d = Diagnostic::warning(format!(
                "field `{fname}` is given twice; the last value is used"
            ))
            .with_code("vrml::duplicate-field")
            .with_label(self.file, self.tspan(name), "given again here")
            .with_label(self.file, fields[prev].name_span, "first given here");
            self.warn(d);
            fields.remove(prev);
        }
        fields.push(Field {
            name: fname,
            name_span: self.tspan(name),
            value,
            value_span,
        });
    }

    /// `name IS interfaceName` (the `IS` is consumed).
    fn is_field(
        &mut self,
        spec: Spec,
        type_name: &str,
        name: Token,
        decl: Option<(Access, FieldType)>,
        fields: &mut Vec<Field>,
    ) {
        let fname = self.lx.text(name).to_string();
        let target = self.lx.peek();
        if target.kind != TokKind::Ident {
            self.unexpected(target, "an interface field name after IS", None);
            self.recover_in_node(spec);
            return;
        }
        self.lx.next_token();
        let iname = self.lx.text(target).to_string();
        let Some(proto) = self.template_of else {
            let d = Diagnostic::error("`IS` is only allowed inside a PROTO body")
                .with_code("vrml::is-outside-proto")
                .with_label(
                    self.file,
                    self.span(name.start, target.end),
                    "not in a PROTO",
                )
                .with_help("give the field a value instead");
            self.error(d);
            return;
        };
        let iface = self
            .doc
            .protos
            .get(proto)
            .and_then(|p| p.decl(&iname))
            .map(|d| (d.access, d.ty));
        let Some((iacc, ity)) = iface else {
            let names: Vec<String> = self
                .doc
                .protos
                .get(proto)
                .map(|p| p.interface.iter().map(|d| d.name.clone()).collect())
                .unwrap_or_default();
            let pname = self
                .doc
                .protos
                .get(proto)
                .map(|p| p.name.clone())
                .unwrap_or_default();
            let help = match nearest(&iname, names.iter().map(String::as_str)) {
                Some(c) => format!("did you mean `{c}`?"),
                None => format!("declare `{iname}` in the interface of PROTO `{pname}`"),
            };
            let d = Diagnostic::error(format!(
                "`{iname}` is not in the interface of PROTO `{pname}`"
            ))
            .with_code("vrml::is-unknown")
            .with_label(self.file, self.tspan(target), "not declared")
            .with_help(help);
            self.error(d);
            return;
        };
        match decl {
            Some((acc, ty)) => {
                let access_ok = match acc {
                    Access::ExposedField => true,
                    Access::Field => iacc == Access::Field,
                    Access::EventIn => matches!(iacc, Access::EventIn),
                    Access::EventOut => matches!(iacc, Access::EventOut),
                };
                if ty != ity || !access_ok {
                    let d = Diagnostic::error(format!(
                        "`{fname} IS {iname}`: `{fname}` is {} {} but `{iname}` is {} {}",
                        acc.keyword(),
                        ty.name(),
                        iacc.keyword(),
                        ity.name()
                    ))
                    .with_code("vrml::is-mismatch")
                    .with_label(self.file, self.span(name.start, target.end), "types differ")
                    .with_help("IS connects an interface item to a node field of the same type");
                    self.error(d);
                    return;
                }
            }
            None if matches!(spec, Spec::Unknown) => {}
            None => {
                let names = self.spec_names(spec);
                let help = nearest(&fname, names.iter().map(String::as_str)).map_or_else(
                    || format!("`{type_name}` has no such field or event"),
                    |c| format!("did you mean `{c}`?"),
                );
                let d = Diagnostic::error(format!("unknown field `{fname}` in `{type_name}`"))
                    .with_code("vrml::unknown-field")
                    .with_label(self.file, self.tspan(name), "unknown field")
                    .with_help(help);
                self.error(d);
                return;
            }
        }
        if !iacc.has_value() {
            return; // an event connection: nothing to substitute
        }
        fields.push(Field {
            name: fname,
            name_span: self.tspan(name),
            value: FieldValue::Is {
                name: iname,
                span: self.tspan(target),
            },
            value_span: self.tspan(target),
        });
    }

    /// A Script interface declaration inside its body (`field SFInt32 x 1`, `eventIn SFTime t`).
    fn script_decl(&mut self, kw: Token, fields: &mut Vec<Field>) {
        let Some(d) = self.interface_decl(kw, false) else {
            return;
        };
        let Some(value) = d.default else { return };
        fields.push(Field {
            name: d.name,
            name_span: d.name_span,
            value,
            value_span: d.name_span,
        });
    }

    // ----- interfaces (PROTO, EXTERNPROTO, Script, built-in tables) ------------------------

    /// `[ decl* ]`; `external` means no default values (EXTERNPROTO).
    pub(super) fn interface(&mut self, external: bool) -> Vec<FieldDecl> {
        let mut out = Vec::new();
        let lb = self.lx.peek();
        if lb.kind != TokKind::LBracket {
            self.unexpected(
                lb,
                "`[` starting the interface",
                Some("write `PROTO Name [ field SFFloat x 0 ] { … }`".into()),
            );
            return out;
        }
        self.lx.next_token();
        loop {
            let t = self.lx.peek();
            match t.kind {
                TokKind::RBracket => {
                    self.lx.next_token();
                    return out;
                }
                TokKind::Eof | TokKind::RBrace => {
                    let d = Diagnostic::error("unclosed `[` of an interface declaration")
                        .with_code("vrml::unclosed")
                        .with_label(
                            self.file,
                            self.tspan(t),
                            format!("found {} here", self.describe(t)),
                        )
                        .with_label(self.file, self.tspan(lb), "this `[` is never closed")
                        .with_help("add the missing `]`");
                    self.error(d);
                    return out;
                }
                TokKind::Ident => {
                    self.lx.next_token();
                    if let Some(d) = self.interface_decl(t, external) {
                        if let Some(prev) = out.iter().find(|p: &&FieldDecl| p.name == d.name) {
                            let e = Diagnostic::error(format!("`{}` is declared twice", d.name))
                                .with_code("vrml::duplicate-decl")
                                .with_label(self.file, d.name_span, "declared again")
                                .with_label(self.file, prev.name_span, "first declared here");
                            self.error(e);
                        } else {
                            out.push(d);
                        }
                    } else {
                        self.skip_to_decl();
                    }
                }
                _ => {
                    self.lx.next_token();
                    self.unexpected(
                        t,
                        "`field`, `exposedField`, `eventIn`, `eventOut` or `]`",
                        None,
                    );
                    self.skip_to_decl();
                }
            }
            if self.aborted {
                return out;
            }
        }
    }

    fn skip_to_decl(&mut self) {
        loop {
            let t = self.lx.peek();
            match t.kind {
                TokKind::Eof | TokKind::RBracket | TokKind::RBrace => return,
                TokKind::Ident
                    if matches!(
                        self.lx.text(t),
                        "field" | "exposedField" | "eventIn" | "eventOut"
                    ) =>
                {
                    return;
                }
                TokKind::LBrace | TokKind::LBracket => self.skip_group(),
                _ => {
                    self.lx.next_token();
                }
            }
        }
    }

    /// One declaration after its keyword `kw` (consumed).
    fn interface_decl(&mut self, kw: Token, external: bool) -> Option<FieldDecl> {
        let access = match self.lx.text(kw) {
            "field" => Access::Field,
            "exposedField" => Access::ExposedField,
            "eventIn" => Access::EventIn,
            "eventOut" => Access::EventOut,
            other => {
                let help = nearest(
                    other,
                    ["field", "exposedField", "eventIn", "eventOut"].into_iter(),
                )
                .map(|c| format!("did you mean `{c}`?"));
                self.unexpected(kw, "`field`, `exposedField`, `eventIn` or `eventOut`", help);
                return None;
            }
        };
        let tt = self.lx.peek();
        let ty = if tt.kind == TokKind::Ident {
            FieldType::from_name(self.lx.text(tt))
        } else {
            None
        };
        let Some(ty) = ty else {
            let help = if tt.kind == TokKind::Ident {
                let s = self.lx.text(tt).to_string();
                nearest(&s, FieldType::ALL.iter().map(|t| t.name()))
                    .map(|c| format!("did you mean `{c}`?"))
            } else {
                None
            };
            self.unexpected(tt, "a field type such as `SFFloat` or `MFVec3f`", help);
            return None;
        };
        self.lx.next_token();
        let nt = self.lx.peek();
        if nt.kind != TokKind::Ident || is_keyword(self.lx.text(nt)) {
            self.unexpected(nt, "a field name", None);
            return None;
        }
        self.lx.next_token();
        let name = self.lx.text(nt).to_string();
        let name_span = self.tspan(nt);
        // `eventIn SFTime t IS x` in a Script inside a PROTO body.
        let is = self.lx.peek();
        if is.kind == TokKind::Ident && self.lx.text(is) == "IS" {
            self.lx.next_token();
            let target = self.lx.next_token();
            let mut default = None;
            if access.has_value() && target.kind == TokKind::Ident {
                default = Some(FieldValue::Is {
                    name: self.lx.text(target).to_string(),
                    span: self.tspan(target),
                });
            }
            return Some(FieldDecl {
                access,
                ty,
                name,
                name_span,
                default,
            });
        }
        let default = if access.has_value() && !external {
            let v = self.value(ty, Spec::Unknown, &name, "the interface")?;
            Some(v)
        } else {
            None
        };
        Some(FieldDecl {
            access,
            ty,
            name,
            name_span,
            default,
        })
    }

    // ----- values -----------------------------------------------------------------------

    fn type_error(&mut self, t: Token, ty: FieldType, field: &str, node: &str) {
        let d = Diagnostic::error(format!(
            "wrong value for `{field}` of `{node}`: expected {}, found {}",
            ty.shape_hint(),
            self.describe(t)
        ))
        .with_code("vrml::type")
        .with_label(
            self.file,
            self.tspan(t),
            format!("expected {}", ty.shape_hint()),
        )
        .with_help(format!("`{field}` is an {} field", ty.name()));
        self.error(d);
    }

    /// A value of type `ty`; `None` after an error has been reported (the caller recovers).
    pub(super) fn value(
        &mut self,
        ty: FieldType,
        spec: Spec,
        field: &str,
        node: &str,
    ) -> Option<FieldValue> {
        use FieldType as T;
        use FieldValue as V;
        let c = Ctx { ty, field, node };
        Some(match ty {
            T::SFBool => V::SFBool(self.sf_bool(&c)?),
            T::SFInt32 => V::SFInt32(self.sf_int(&c)?),
            T::SFFloat => V::SFFloat(self.sf_float(&c)?),
            T::SFDouble => V::SFDouble(self.sf_float(&c)?),
            T::SFTime => V::SFTime(self.sf_float(&c)?),
            T::SFVec2f => {
                let [a, b] = self.floats::<2>(&c)?;
                V::SFVec2f(DVec2::new(a, b))
            }
            T::SFVec3f => V::SFVec3f(DVec3::from_array(self.floats::<3>(&c)?)),
            T::SFColor => V::SFColor(DVec3::from_array(self.floats::<3>(&c)?)),
            T::SFRotation => V::SFRotation(self.floats::<4>(&c)?),
            T::SFString => V::SFString(self.sf_string(&c)?),
            T::SFImage => V::SFImage(self.sf_image(&c)?),
            T::SFNode => V::SFNode(self.sf_node(&c)?),
            T::MFBool => V::MFBool(self.mf(&c, spec, |p, c| p.sf_bool(c))?),
            T::MFInt32 => V::MFInt32(self.mf_int(&c, spec)?),
            T::MFFloat => V::MFFloat(
                self.mf_floats::<1>(&c, spec)?
                    .into_iter()
                    .map(|[a]| a)
                    .collect(),
            ),
            T::MFDouble => V::MFDouble(
                self.mf_floats::<1>(&c, spec)?
                    .into_iter()
                    .map(|[a]| a)
                    .collect(),
            ),
            T::MFTime => V::MFTime(
                self.mf_floats::<1>(&c, spec)?
                    .into_iter()
                    .map(|[a]| a)
                    .collect(),
            ),
            T::MFVec2f => V::MFVec2f(
                self.mf_floats::<2>(&c, spec)?
                    .into_iter()
                    .map(DVec2::from_array)
                    .collect(),
            ),
            T::MFVec3f => V::MFVec3f(
                self.mf_floats::<3>(&c, spec)?
                    .into_iter()
                    .map(DVec3::from_array)
                    .collect(),
            ),
            T::MFColor => V::MFColor(
                self.mf_floats::<3>(&c, spec)?
                    .into_iter()
                    .map(DVec3::from_array)
                    .collect(),
            ),
            T::MFRotation => V::MFRotation(self.mf_floats::<4>(&c, spec)?),
            T::MFString => V::MFString(self.mf(&c, spec, |p, c| p.sf_string(c))?),
            T::MFNode => V::MFNode(self.mf_node(&c)?),
        })
    }

    fn sf_bool(&mut self, c: &Ctx) -> Option<bool> {
        let t = self.lx.peek();
        if t.kind == TokKind::Ident {
            match self.lx.text(t) {
                "TRUE" => {
                    self.lx.next_token();
                    return Some(true);
                }
                "FALSE" => {
                    self.lx.next_token();
                    return Some(false);
                }
                s if s.eq_ignore_ascii_case("true") || s.eq_ignore_ascii_case("false") => {
                    let d = Diagnostic::error(format!("`{s}` is not a VRML boolean"))
                        .with_code("vrml::type")
                        .with_label(self.file, self.tspan(t), "booleans are upper case")
                        .with_help(format!("write `{}`", s.to_ascii_uppercase()));
                    self.lx.next_token();
                    self.error(d);
                    return None;
                }
                _ => {}
            }
        }
        self.type_error(t, c.ty, c.field, c.node);
        None
    }

    /// The next number token's bytes, or a type error.
    #[inline]
    fn number_bytes(&mut self, c: &Ctx) -> Option<(usize, usize)> {
        match self.lx.scan_number() {
            Some(r) => Some(r),
            None => {
                let t = self.lx.peek();
                self.type_error(t, c.ty, c.field, c.node);
                None
            }
        }
    }

    fn bad_number(&mut self, s: usize, e: usize, what: &str, c: &Ctx) {
        let text: String = String::from_utf8_lossy(self.lx.src().get(s..e).unwrap_or(&[]))
            .chars()
            .take(30)
            .collect();
        let d = Diagnostic::error(format!("`{text}` is not {what}"))
            .with_code("vrml::number")
            .with_label(self.file, Span::new(s, e), format!("not {what}"))
            .with_help(format!("`{}` is an {} field", c.field, c.ty.name()));
        self.error(d);
    }

    fn sf_float(&mut self, c: &Ctx) -> Option<f64> {
        let (s, e) = self.number_bytes(c)?;
        match parse_float(&self.lx.src()[s..e]) {
            Some(v) => Some(v),
            None => {
                self.bad_number(s, e, "a number", c);
                None
            }
        }
    }

    fn int_at(&mut self, s: usize, e: usize, c: &Ctx) -> Option<i32> {
        let b = &self.lx.src()[s..e];
        match parse_int(b).map(i32::try_from) {
            Some(Ok(v)) => Some(v),
            Some(Err(_)) => {
                self.bad_number(s, e, "a 32-bit integer", c);
                None
            }
            None => {
                let what = if parse_float(b).is_some() {
                    "an integer (it has a fraction or exponent)"
                } else {
                    "an integer"
                };
                self.bad_number(s, e, what, c);
                None
            }
        }
    }

    fn sf_int(&mut self, c: &Ctx) -> Option<i32> {
        let (s, e) = self.number_bytes(c)?;
        self.int_at(s, e, c)
    }

    fn floats<const N: usize>(&mut self, c: &Ctx) -> Option<[f64; N]> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.sf_float(c)?;
        }
        Some(out)
    }

    fn sf_string(&mut self, c: &Ctx) -> Option<String> {
        let t = self.lx.peek();
        match t.kind {
            TokKind::Str => {
                self.lx.next_token();
                Some(unescape(self.lx.text(t)))
            }
            TokKind::UnterminatedStr => {
                self.lx.next_token();
                let d = Diagnostic::error("unterminated string")
                    .with_code("vrml::unterminated-string")
                    .with_label(
                        self.file,
                        Span::new(t.start, t.start + 1),
                        "this string is never closed",
                    )
                    .with_help("add the closing `\"` (write `\\\"` for a quote inside a string)");
                self.error(d);
                None
            }
            _ => {
                self.type_error(t, c.ty, c.field, c.node);
                None
            }
        }
    }

    fn sf_image(&mut self, c: &Ctx) -> Option<Image> {
        let w = self.sf_int(c)?;
        let h = self.sf_int(c)?;
        let n = self.sf_int(c)?;
        let start = self.lx.pos();
        if w < 0 || h < 0 || !(0..=4).contains(&n) {
            let d = Diagnostic::error(format!("SFImage header `{w} {h} {n}` is invalid"))
                .with_code("vrml::image")
                .with_label(
                    self.file,
                    Span::new(start.saturating_sub(1), start),
                    "after this",
                )
                .with_help(
                    "write width height components (components 1 to 4), then width*height pixels",
                );
            self.error(d);
            return None;
        }
        let count = u64::from(w.unsigned_abs()) * u64::from(h.unsigned_abs());
        let mut pixels = Vec::with_capacity(count.min(1 << 20) as usize);
        for _ in 0..count {
            let (s, e) = self.number_bytes(c)?;
            match parse_int(&self.lx.src()[s..e]) {
                Some(v) if (i64::from(i32::MIN)..=i64::from(u32::MAX)).contains(&v) => {
                    pixels.push(v as u32)
                }
                _ => {
                    self.bad_number(s, e, "a pixel value", c);
                    return None;
                }
            }
        }
        Some(Image {
            width: w.unsigned_abs(),
            height: h.unsigned_abs(),
            components: n.unsigned_abs(),
            pixels,
        })
    }

    fn sf_node(&mut self, c: &Ctx) -> Option<Option<NodeRef>> {
        let t = self.lx.peek();
        match t.kind {
            TokKind::Ident if self.lx.text(t) == "NULL" => {
                self.lx.next_token();
                Some(None)
            }
            TokKind::Ident => {
                let r = self.node_statement();
                // A failed node statement has reported its error; the field is just unset.
                Some(r)
            }
            _ => {
                let help = if t.kind == TokKind::LBracket {
                    format!("`{}` holds a single node: remove the `[ ]`", c.field)
                } else {
                    format!(
                        "`{}` is an SFNode field: write a node, `USE name` or NULL",
                        c.field
                    )
                };
                let d = Diagnostic::error(format!(
                    "expected a node for `{}`, found {}",
                    c.field,
                    self.describe(t)
                ))
                .with_code("vrml::type")
                .with_label(self.file, self.tspan(t), "expected a node")
                .with_help(help);
                self.error(d);
                None
            }
        }
    }

    /// Reports the end of a broken array: missing `]` or a bad element. Returns after skipping
    /// to the `]` (consumed) or to where the node body can continue.
    fn array_error(&mut self, lb: Token, spec: Spec, c: &Ctx) {
        let t = self.lx.peek();
        match t.kind {
            TokKind::Eof | TokKind::RBrace => {
                let d = Diagnostic::error(format!("unclosed `[` in `{}`", c.field))
                    .with_code("vrml::unclosed")
                    .with_label(
                        self.file,
                        self.tspan(t),
                        format!("found {} before `]`", self.describe(t)),
                    )
                    .with_label(self.file, self.tspan(lb), "this `[` is never closed")
                    .with_help("add the missing `]`");
                self.error(d);
                return;
            }
            TokKind::Ident if self.spec_decl(spec, self.lx.text(t)).is_some() => {
                let d = Diagnostic::error(format!("unclosed `[` in `{}`", c.field))
                    .with_code("vrml::unclosed")
                    .with_label(self.file, self.tspan(t), "the next field starts before `]`")
                    .with_label(self.file, self.tspan(lb), "this `[` is never closed")
                    .with_help("add the missing `]`");
                self.error(d);
                return;
            }
            _ => {}
        }
        self.type_error(t, c.ty, c.field, c.node);
        self.skip_to_close(spec);
    }

    /// Skips to and consumes the `]` of the current array, stopping early (not consuming) at
    /// `}`, the end of input or a field name of the current node.
    fn skip_to_close(&mut self, spec: Spec) {
        loop {
            let t = self.lx.peek();
            match t.kind {
                TokKind::RBracket => {
                    self.lx.next_token();
                    return;
                }
                TokKind::Eof | TokKind::RBrace => return,
                TokKind::LBrace | TokKind::LBracket => self.skip_group(),
                TokKind::Ident if self.spec_decl(spec, self.lx.text(t)).is_some() => return,
                _ => {
                    self.lx.next_token();
                }
            }
        }
    }

    /// A generic MF value: `[ sf* ]` or one `sf`.
    fn mf<T>(
        &mut self,
        c: &Ctx,
        spec: Spec,
        mut one: impl FnMut(&mut Self, &Ctx) -> Option<T>,
    ) -> Option<Vec<T>> {
        let lb = self.lx.peek();
        if lb.kind != TokKind::LBracket {
            return one(self, c).map(|v| vec![v]);
        }
        self.lx.next_token();
        let mut out = Vec::new();
        loop {
            let t = self.lx.peek();
            match t.kind {
                TokKind::RBracket => {
                    self.lx.next_token();
                    return Some(out);
                }
                TokKind::Eof | TokKind::RBrace => {
                    self.array_error(lb, spec, c);
                    return None;
                }
                _ => {
                    let before = self.lx.pos();
                    match one(self, c) {
                        Some(v) => out.push(v),
                        None => {
                            if self.lx.pos() == before {
                                self.lx.next_token();
                            }
                            self.skip_to_close(spec);
                            return None;
                        }
                    }
                }
            }
        }
    }

    /// `[ n n n … ]` in groups of `N` (the hot loop of mesh files), or one group.
    fn mf_floats<const N: usize>(&mut self, c: &Ctx, spec: Spec) -> Option<Vec<[f64; N]>> {
        if self.lx.peek_byte() != Some(b'[') {
            return self.floats::<N>(c).map(|v| vec![v]);
        }
        let lb = self.lx.next_token();
        let mut out: Vec<[f64; N]> = Vec::new();
        loop {
            let mut v = [0.0; N];
            #[allow(clippy::needless_range_loop)] // `k` also says how much of a value was read
            for k in 0..N {
                if let Some(x) = self.lx.float_fast() {
                    v[k] = x;
                    continue;
                }
                match self.lx.scan_number() {
                    Some((s, e)) => match parse_float(&self.lx.src()[s..e]) {
                        Some(x) => v[k] = x,
                        None => {
                            self.bad_number(s, e, "a number", c);
                            self.skip_to_close(spec);
                            return None;
                        }
                    },
                    None => {
                        if self.lx.peek_byte() == Some(b']') {
                            self.lx.next_token();
                            if k == 0 {
                                return Some(out);
                            }
                            let at = self.lx.pos();
                            let d = Diagnostic::error(format!(
                                "`{}` has {} number(s) left over: an {} value needs {N}",
                                c.field,
                                k,
                                c.ty.name()
                            ))
                            .with_code("vrml::type")
                            .with_label(
                                self.file,
                                Span::new(at - 1, at),
                                "incomplete value before `]`",
                            )
                            .with_help(format!(
                                "`{}` holds {}",
                                c.field,
                                c.ty.shape_hint()
                            ));
                            self.error(d);
                            return None;
                        }
                        self.array_error(lb, spec, c);
                        return None;
                    }
                }
            }
            out.push(v);
        }
    }

    fn mf_int(&mut self, c: &Ctx, spec: Spec) -> Option<Vec<i32>> {
        if self.lx.peek_byte() != Some(b'[') {
            return self.sf_int(c).map(|v| vec![v]);
        }
        let lb = self.lx.next_token();
        let mut out = Vec::new();
        loop {
            if let Some(v) = self.lx.int_fast() {
                out.push(v);
                continue;
            }
            match self.lx.scan_number() {
                Some((s, e)) => match self.int_at(s, e, c) {
                    Some(v) => out.push(v),
                    None => {
                        self.skip_to_close(spec);
                        return None;
                    }
                },
                None => {
                    if self.lx.peek_byte() == Some(b']') {
                        self.lx.next_token();
                        return Some(out);
                    }
                    self.array_error(lb, spec, c);
                    return None;
                }
            }
        }
    }

    fn mf_node(&mut self, c: &Ctx) -> Option<Vec<NodeRef>> {
        let lb = self.lx.peek();
        match lb.kind {
            TokKind::LBracket => {}
            TokKind::Ident if self.lx.text(lb) == "NULL" => {
                self.lx.next_token();
                return Some(Vec::new());
            }
            TokKind::Ident => return Some(self.node_statement().into_iter().collect()),
            _ => {
                let d = Diagnostic::error(format!(
                    "expected nodes for `{}`, found {}",
                    c.field,
                    self.describe(lb)
                ))
                .with_code("vrml::type")
                .with_label(self.file, self.tspan(lb), "expected `[` or a node")
                .with_help(format!(
                    "`{}` is an MFNode field: write `[ Node {{ … }} … ]`",
                    c.field
                ));
                self.error(d);
                return None;
            }
        }
        self.lx.next_token();
        let mut out = Vec::new();
        loop {
            let t = self.lx.peek();
            match t.kind {
                TokKind::RBracket => {
                    self.lx.next_token();
                    return Some(out);
                }
                TokKind::Eof => {
                    let d = Diagnostic::error(format!("unclosed `[` in `{}`", c.field))
                        .with_code("vrml::unclosed")
                        .with_label(self.file, self.tspan(t), "the file ends here")
                        .with_label(self.file, self.tspan(lb), "this `[` is never closed")
                        .with_help("add the missing `]`");
                    self.error(d);
                    return Some(out);
                }
                TokKind::RBrace => {
                    let d = Diagnostic::error(format!("unclosed `[` in `{}`", c.field))
                        .with_code("vrml::unclosed")
                        .with_label(self.file, self.tspan(t), "`}` before `]`")
                        .with_label(self.file, self.tspan(lb), "this `[` is never closed")
                        .with_help("add the missing `]`");
                    self.error(d);
                    return Some(out);
                }
                TokKind::Ident if self.lx.text(t) == "NULL" => {
                    self.lx.next_token();
                }
                TokKind::Ident => {
                    if self.statement_keyword(t) {
                        continue;
                    }
                    if let Some(r) = self.node_statement() {
                        out.push(r);
                    } else {
                        self.skip_to_node();
                    }
                }
                _ => {
                    self.lx.next_token();
                    self.unexpected(t, &format!("a node or `]` in `{}`", c.field), None);
                    self.skip_to_node();
                }
            }
            if self.aborted {
                return Some(out);
            }
        }
    }

    /// After a broken element of an MFNode list: skips to the next identifier or `]`/`}`.
    fn skip_to_node(&mut self) {
        loop {
            let t = self.lx.peek();
            match t.kind {
                TokKind::Eof | TokKind::Ident | TokKind::RBracket | TokKind::RBrace => return,
                TokKind::LBrace | TokKind::LBracket => self.skip_group(),
                _ => {
                    self.lx.next_token();
                }
            }
        }
    }

    /// The value of a field whose type is unknown (fields of unknown nodes, and the value
    /// after an unknown field name, to skip it cleanly).
    pub(super) fn generic_value(&mut self) -> FieldValue {
        let t = self.lx.peek();
        match t.kind {
            TokKind::LBracket => {
                let lb = self.lx.next_token();
                let mut atoms = Vec::new();
                let mut nodes = Vec::new();
                loop {
                    let t = self.lx.peek();
                    match t.kind {
                        TokKind::RBracket => {
                            self.lx.next_token();
                            break;
                        }
                        TokKind::Eof | TokKind::RBrace => {
                            let d = Diagnostic::error("unclosed `[`")
                                .with_code("vrml::unclosed")
                                .with_label(
                                    self.file,
                                    self.tspan(t),
                                    format!("found {} before `]`", self.describe(t)),
                                )
                                .with_label(self.file, self.tspan(lb), "this `[` is never closed")
                                .with_help("add the missing `]`");
                            self.error(d);
                            break;
                        }
                        TokKind::Ident | TokKind::Number | TokKind::Str => {
                            if let Some(a) = self.atom() {
                                atoms.push(a);
                            } else if let Some(r) = self.node_statement() {
                                nodes.push(r);
                            } else {
                                self.skip_to_node();
                            }
                        }
                        _ => {
                            self.lx.next_token();
                        }
                    }
                    if self.aborted {
                        break;
                    }
                }
                if atoms.is_empty() && !nodes.is_empty() {
                    FieldValue::MFNode(nodes)
                } else {
                    FieldValue::Generic(atoms)
                }
            }
            TokKind::Ident => {
                let s = self.lx.text(t);
                if s == "NULL" {
                    self.lx.next_token();
                    return FieldValue::SFNode(None);
                }
                if let Some(a) = self.atom() {
                    return FieldValue::Generic(vec![a]);
                }
                let mut la = self.lx;
                la.next_token();
                if matches!(s, "DEF" | "USE") || la.peek().kind == TokKind::LBrace {
                    return FieldValue::SFNode(self.node_statement());
                }
                FieldValue::Generic(Vec::new())
            }
            TokKind::Number | TokKind::Str => {
                let mut atoms = Vec::new();
                let first = t.kind;
                while self.lx.peek().kind == first {
                    match self.atom() {
                        Some(a) => atoms.push(a),
                        None => break,
                    }
                }
                FieldValue::Generic(atoms)
            }
            _ => FieldValue::Generic(Vec::new()),
        }
    }

    /// A number, string or boolean; `None` (nothing consumed) for anything else.
    fn atom(&mut self) -> Option<Atom> {
        let t = self.lx.peek();
        match t.kind {
            TokKind::Number => {
                self.lx.next_token();
                match parse_float(self.lx.text(t).as_bytes())
                    .or_else(|| parse_int(self.lx.text(t).as_bytes()).map(|v| v as f64))
                {
                    Some(v) => Some(Atom::Number(v)),
                    None => {
                        let d = Diagnostic::error(format!("{} is not a number", self.describe(t)))
                            .with_code("vrml::number")
                            .with_label(self.file, self.tspan(t), "not a number");
                        self.error(d);
                        Some(Atom::Number(f64::NAN))
                    }
                }
            }
            TokKind::Str => {
                self.lx.next_token();
                Some(Atom::Str(unescape(self.lx.text(t))))
            }
            TokKind::Ident if self.lx.text(t) == "TRUE" => {
                self.lx.next_token();
                Some(Atom::Bool(true))
            }
            TokKind::Ident if self.lx.text(t) == "FALSE" => {
                self.lx.next_token();
                Some(Atom::Bool(false))
            }
            _ => None,
        }
    }
}

/// What is being parsed, for messages.
struct Ctx<'c> {
    ty: FieldType,
    field: &'c str,
    node: &'c str,
}
