//! Reading `semantics.toml`: TOML syntax, then the schema, with a span on every diagnostic.
//!
//! The document is parsed into `toml::de::DeTable`, which keeps the byte range of every key and
//! value, and then walked by hand so that each problem (an unknown key, a wrong type, a label
//! that is not a feature point of the standard) is reported where it was written, with a hint.
//! All problems of the file are collected, not only the first.

use crate::error::SemanticsError;
use crate::model::{FapuKind, FpId, Role};
use crate::schema::*;
use crate::standard::{fapu_kind, standard};
use crate::suggest::nearest;
use fdt_diag::{Diagnostic, Diagnostics, FileId, SourceMap, Span};
use glam::DVec3;
use std::collections::BTreeMap;
use std::path::Path;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

type Entry<'a, 'i> = (
    &'a Spanned<std::borrow::Cow<'i, str>>,
    &'a Spanned<DeValue<'i>>,
);

const TOP_KEYS: &[&str] = &[
    "model",
    "objects",
    "feature_points",
    "feature_point_file",
    "absent",
    "frame",
    "fapu",
    "faps",
    "lip_contours",
];
const MODEL_KEYS: &[&str] = &["name", "description", "units", "source", "license"];
const FP_KEYS: &[&str] = &["object", "vertex", "centroid", "point"];
const FRAME_KEYS: &[&str] = &["x", "y", "origin"];
const FAPU_KEYS: &[&str] = &["IRISD0", "ES0", "ENS0", "MNS0", "MW0", "AU"];

/// Reads and checks a semantics file, and the feature point list it names.
///
/// The file (and the list) are added to `sources`, so the diagnostics can be rendered. On
/// success the warnings found are returned with the file; [`SemanticsError::Io`] means a file
/// could not be read, [`SemanticsError::Invalid`] that the input has errors (a file that is not
/// UTF-8 among them: its diagnostic points at the first bad byte).
pub fn load_semantics(
    path: &Path,
    sources: &mut SourceMap,
) -> Result<(SemanticsFile, Diagnostics), SemanticsError> {
    let name = path.display().to_string();
    let text = read_text(path, &name, "the semantics file", sources)?;
    let (mut sem, mut diags) =
        parse_semantics(&name, &text, sources).map_err(SemanticsError::Invalid)?;
    sem.path = Some(path.to_path_buf());
    if let Some(list) = sem.feature_point_file.clone() {
        let list_path = path
            .parent()
            .unwrap_or_else(|| Path::new(""))
            .join(&list.value);
        let name = list_path.display().to_string();
        let list_text = read_text(&list_path, &name, "the feature point list", sources)?;
        let entries = parse_feature_point_list(&name, &list_text, sources)
            .map_err(SemanticsError::Invalid)?;
        merge_feature_point_list(&mut sem, entries, &mut diags);
        if diags.has_errors() {
            return Err(SemanticsError::Invalid(diags));
        }
    }
    Ok((sem, diags))
}

/// Reads a UTF-8 text file. A file in another encoding is an input error (exit code 1) at its
/// first bad byte, with a hint, rather than an I/O error without a location; the decoded text is
/// added to `sources` under `name` for the diagnostic to show.
fn read_text(
    path: &Path,
    name: &str,
    what: &str,
    sources: &mut SourceMap,
) -> Result<String, SemanticsError> {
    let bytes = std::fs::read(path).map_err(|e| SemanticsError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    match fdt_diag::decode_utf8(&bytes) {
        (text, None) => Ok(text),
        (text, Some(bad)) => {
            let file = sources.add(name, text);
            let mut diags = Diagnostics::new();
            diags.push(bad.diagnostic(
                file,
                "semantics::utf8",
                what,
                "semantics files and feature point lists",
            ));
            Err(SemanticsError::Invalid(diags))
        }
    }
}

/// Adds the entries of a feature point list to a semantics file, reporting labels given twice
/// or declared absent.
pub fn merge_feature_point_list(
    sem: &mut SemanticsFile,
    entries: Vec<FpBinding>,
    diags: &mut Diagnostics,
) {
    for b in entries {
        if let Some(prev) = sem.feature_point(b.id) {
            diags.push(duplicate_fp(b.id, b.id_at, prev.id_at));
            continue;
        }
        if let Some(a) = sem.absent(b.id) {
            diags.push(defined_and_absent(b.id, b.id_at, a.id_at));
            continue;
        }
        sem.feature_points.push(b);
    }
}

fn duplicate_fp(id: FpId, at: SrcSpan, first: SrcSpan) -> Diagnostic {
    Diagnostic::error(format!("feature point {id} is given twice"))
        .with_code("semantics::duplicate-fp")
        .with_label(at.file, at.span, "given again here")
        .with_label(first.file, first.span, "first given here")
        .with_help("keep one definition of each feature point")
}

fn defined_and_absent(id: FpId, at: SrcSpan, absent: SrcSpan) -> Diagnostic {
    Diagnostic::error(format!(
        "feature point {id} is both given and declared absent"
    ))
    .with_code("semantics::absent-and-defined")
    .with_label(at.file, at.span, "given here")
    .with_label(absent.file, absent.span, "declared absent here")
    .with_help(format!(
        "remove {id} from [absent] or remove its definition"
    ))
}

/// Parses and checks a semantics file held in memory (it is added to `sources` as `name`).
///
/// A `feature_point_file` is recorded but not read; [`load_semantics`] reads it. `Err` carries
/// every diagnostic, at least one an error.
pub fn parse_semantics(
    name: &str,
    text: &str,
    sources: &mut SourceMap,
) -> Result<(SemanticsFile, Diagnostics), Diagnostics> {
    let file = sources.add(name, text);
    let mut p = Parser {
        file,
        diags: Diagnostics::new(),
    };
    let doc = match DeTable::parse(text) {
        Ok(d) => d,
        Err(e) => {
            let span = e.span().unwrap_or(0..0);
            p.diags.push(
                Diagnostic::error(format!(
                    "invalid TOML: {}",
                    e.message().trim_end().replace('\n', " ")
                ))
                .with_code("semantics::toml")
                .with_label(file, Span::from(span), "here")
                .with_help("see docs/semantics.md for the file's syntax and schema"),
            );
            return Err(p.diags);
        }
    };
    let sem = p.document(doc.get_ref());
    match sem {
        Some(s) if !p.diags.has_errors() => Ok((s, p.diags)),
        _ => Err(p.diags),
    }
}

/// Parses a feature point list: TSV or CSV with the columns `fp`, `object`, `vertex` (a header
/// line naming them is required; `#` starts a comment line).
///
/// The separator is a tab when the header has one, else a comma.
pub fn parse_feature_point_list(
    name: &str,
    text: &str,
    sources: &mut SourceMap,
) -> Result<Vec<FpBinding>, Diagnostics> {
    let file = sources.add(name, text);
    let mut diags = Diagnostics::new();
    let mut out: Vec<FpBinding> = Vec::new();
    let mut columns: Option<(char, [usize; 3])> = None;
    let mut offset = 0usize;
    for line in text.split_inclusive('\n') {
        let start = offset;
        offset += line.len();
        let body = line.trim_end_matches(['\n', '\r']);
        if body.trim().is_empty() || body.trim_start().starts_with('#') {
            continue;
        }
        let line_span = SrcSpan {
            file,
            span: Span::new(start, start + body.len()),
        };
        let Some((sep, cols)) = columns else {
            let sep = if body.contains('\t') { '\t' } else { ',' };
            let names: Vec<&str> = body.split(sep).map(str::trim).collect();
            let mut idx = [usize::MAX; 3];
            for (k, want) in ["fp", "object", "vertex"].iter().enumerate() {
                match names.iter().position(|n| n == want) {
                    Some(i) => idx[k] = i,
                    None => {
                        diags.push(
                            Diagnostic::error(format!(
                                "the feature point list has no `{want}` column"
                            ))
                            .with_code("semantics::fp-list-header")
                            .with_label(file, line_span.span, "header line")
                            .with_help(
                                "the first line must name the columns, e.g. `fp\tobject\tvertex`",
                            ),
                        );
                    }
                }
            }
            if diags.has_errors() {
                return Err(diags);
            }
            columns = Some((sep, idx));
            continue;
        };
        // Cells with their spans.
        let mut cells = Vec::new();
        let mut pos = start;
        for cell in body.split(sep) {
            let lead = cell.len() - cell.trim_start().len();
            let t = cell.trim();
            cells.push((t, Span::new(pos + lead, pos + lead + t.len())));
            pos += cell.len() + sep.len_utf8();
        }
        let get = |k: usize| cells.get(cols[k]).copied();
        let (Some(fp), Some(obj), Some(vtx)) = (get(0), get(1), get(2)) else {
            diags.push(
                Diagnostic::error("this line has too few columns")
                    .with_code("semantics::fp-list-columns")
                    .with_label(file, line_span.span, "expected fp, object and vertex")
                    .with_help(format!(
                        "separate the columns with {}",
                        if sep == '\t' { "tabs" } else { "commas" }
                    )),
            );
            continue;
        };
        let id_at = SrcSpan { file, span: fp.1 };
        let Some(id) = check_fp_label(fp.0, id_at, &mut diags) else {
            continue;
        };
        let vertex = match vtx.0.parse::<u32>() {
            Ok(v) => v,
            Err(_) => {
                diags.push(
                    Diagnostic::error(format!("`{}` is not a vertex index", vtx.0))
                        .with_code("semantics::wrong-type")
                        .with_label(file, vtx.1, "expected a whole number ≥ 0")
                        .with_help("vertex indices count from 0 in the mesh's positions"),
                );
                continue;
            }
        };
        if obj.0.is_empty() {
            diags.push(
                Diagnostic::error("the object name is empty")
                    .with_code("semantics::wrong-type")
                    .with_label(file, obj.1, "expected a scene object name"),
            );
            continue;
        }
        if let Some(prev) = out.iter().find(|b| b.id == id) {
            diags.push(duplicate_fp(id, id_at, prev.id_at));
            continue;
        }
        out.push(FpBinding {
            id,
            id_at,
            spec: FpSpec::Vertex {
                object: Located {
                    value: obj.0.to_string(),
                    at: SrcSpan { file, span: obj.1 },
                },
                vertex: Located {
                    value: vertex,
                    at: SrcSpan { file, span: vtx.1 },
                },
            },
        });
    }
    if columns.is_none() {
        diags.push(
            Diagnostic::error("the feature point list is empty")
                .with_code("semantics::fp-list-header")
                .with_label(file, Span::new(0, 0), "no header line")
                .with_help("the first line must name the columns, e.g. `fp\tobject\tvertex`"),
        );
    }
    if diags.has_errors() {
        Err(diags)
    } else {
        Ok(out)
    }
}

/// Checks a feature point label: syntax, canonical spelling, and membership in the standard.
fn check_fp_label(label: &str, at: SrcSpan, diags: &mut Diagnostics) -> Option<FpId> {
    let id = match label.parse::<FpId>() {
        Ok(id) => id,
        Err(e) => {
            diags.push(
                Diagnostic::error(e)
                    .with_code("semantics::unknown-fp")
                    .with_label(at.file, at.span, "not a label")
                    .with_help("feature point labels are `group.index`, like `2.1` or `11.6`"),
            );
            return None;
        }
    };
    if id.to_string() != label {
        diags.push(
            Diagnostic::error(format!("write the feature point label `{label}` as `{id}`"))
                .with_code("semantics::fp-label-spelling")
                .with_label(at.file, at.span, "not the standard's spelling")
                .with_help(format!("write `{id}`")),
        );
        return None;
    }
    if standard().fp(id).is_none() {
        diags.push(unknown_fp(id, at));
        return None;
    }
    Some(id)
}

fn unknown_fp(id: FpId, at: SrcSpan) -> Diagnostic {
    let std = standard();
    let in_group: Vec<FpId> = std
        .feature_points
        .keys()
        .filter(|k| k.group == id.group)
        .copied()
        .collect();
    let help = match (in_group.first(), in_group.last()) {
        (Some(first), Some(last)) => {
            format!("group {} of the standard has {first} to {last}", id.group)
        }
        _ => "the standard's feature points are in groups 2 to 11 (2.1 … 11.6)".to_string(),
    };
    Diagnostic::error(format!("{id} is not a feature point of MPEG-4"))
        .with_code("semantics::unknown-fp")
        .with_label(at.file, at.span, "not in the standard")
        .with_help(help)
}

fn misplaced_top_level(key: &str) -> String {
    format!(
        "`{key}` is a top-level key: TOML puts every key after a [table] header into that table, so write `{key}` above the first header"
    )
}

struct Parser {
    file: FileId,
    diags: Diagnostics,
}

fn type_name(v: &DeValue<'_>) -> &'static str {
    match v {
        DeValue::String(_) => "a string",
        DeValue::Integer(_) => "an integer",
        DeValue::Float(_) => "a float",
        DeValue::Boolean(_) => "a boolean",
        DeValue::Datetime(_) => "a date",
        DeValue::Array(_) => "an array",
        DeValue::Table(_) => "a table",
    }
}

/// Entries of a table in file order (the map itself is sorted by key).
fn entries<'a, 'i>(t: &'a DeTable<'i>) -> Vec<Entry<'a, 'i>> {
    let mut v: Vec<Entry<'a, 'i>> = t.iter().collect();
    v.sort_by_key(|(k, _)| k.span().start);
    v
}

impl Parser {
    fn at(&self, span: std::ops::Range<usize>) -> SrcSpan {
        SrcSpan {
            file: self.file,
            span: Span::from(span),
        }
    }

    fn error(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    fn unknown_key(
        &mut self,
        table: &str,
        key: &Spanned<std::borrow::Cow<'_, str>>,
        keys: &[&str],
    ) {
        let name = key.get_ref().as_ref();
        let mut d = Diagnostic::error(format!("unknown key `{name}` in {table}"))
            .with_code("semantics::unknown-key")
            .with_label(self.file, Span::from(key.span()), "unknown key");
        d = match nearest(name, keys.iter().copied()) {
            Some(s) => d.with_help(format!("did you mean `{s}`?")),
            None if TOP_KEYS.contains(&name) => d.with_help(misplaced_top_level(name)),
            None => d.with_help(format!("the keys of {table} are: {}", keys.join(", "))),
        };
        self.error(d);
    }

    fn wrong_type(&mut self, what: &str, v: &Spanned<DeValue<'_>>, expected: &str, help: &str) {
        let d = Diagnostic::error(format!(
            "{what} must be {expected}, not {}",
            type_name(v.get_ref())
        ))
        .with_code("semantics::wrong-type")
        .with_label(
            self.file,
            Span::from(v.span()),
            format!("expected {expected}"),
        )
        .with_help(help.to_string());
        self.error(d);
    }

    fn string(
        &mut self,
        what: &str,
        v: &Spanned<DeValue<'_>>,
        help: &str,
    ) -> Option<Located<String>> {
        match v.get_ref() {
            DeValue::String(s) => Some(Located {
                value: s.to_string(),
                at: self.at(v.span()),
            }),
            _ => {
                self.wrong_type(what, v, "a string", help);
                None
            }
        }
    }

    fn table<'a, 'i>(
        &mut self,
        what: &str,
        v: &'a Spanned<DeValue<'i>>,
        help: &str,
    ) -> Option<&'a DeTable<'i>> {
        match v.get_ref() {
            DeValue::Table(t) => Some(t),
            _ => {
                self.wrong_type(what, v, "a table", help);
                None
            }
        }
    }

    fn number(&mut self, what: &str, v: &Spanned<DeValue<'_>>) -> Option<f64> {
        let n = match v.get_ref() {
            DeValue::Integer(i) => i64::from_str_radix(i.as_str(), i.radix())
                .ok()
                .map(|i| i as f64),
            DeValue::Float(f) => f.as_str().parse::<f64>().ok(),
            _ => {
                self.wrong_type(what, v, "a number", "write a number such as `1.5`");
                return None;
            }
        };
        match n {
            Some(x) if x.is_finite() => Some(x),
            _ => {
                self.error(
                    Diagnostic::error(format!("{what} must be a finite number"))
                        .with_code("semantics::bad-number")
                        .with_label(self.file, Span::from(v.span()), "not finite")
                        .with_help("write a number such as `1.5`"),
                );
                None
            }
        }
    }

    fn index(&mut self, what: &str, v: &Spanned<DeValue<'_>>) -> Option<Located<u32>> {
        let at = self.at(v.span());
        match v.get_ref() {
            DeValue::Integer(i) => match i64::from_str_radix(i.as_str(), i.radix()) {
                Ok(n) if (0..=i64::from(u32::MAX)).contains(&n) => Some(Located {
                    value: n as u32,
                    at,
                }),
                _ => {
                    self.error(
                        Diagnostic::error(format!("{what}: `{i}` is not a vertex index"))
                            .with_code("semantics::bad-vertex")
                            .with_label(self.file, Span::from(v.span()), "negative or too large")
                            .with_help("vertex indices count from 0 in the mesh's positions"),
                    );
                    None
                }
            },
            _ => {
                self.wrong_type(
                    what,
                    v,
                    "an integer",
                    "vertex indices are whole numbers counted from 0",
                );
                None
            }
        }
    }

    fn vec3(&mut self, what: &str, v: &Spanned<DeValue<'_>>) -> Option<Located<DVec3>> {
        let help = "write three numbers, like `[0.0, 1.5, -2]`";
        let DeValue::Array(a) = v.get_ref() else {
            self.wrong_type(what, v, "an array of three numbers", help);
            return None;
        };
        if a.len() != 3 {
            self.error(
                Diagnostic::error(format!("{what} must have three numbers, not {}", a.len()))
                    .with_code("semantics::wrong-type")
                    .with_label(self.file, Span::from(v.span()), "expected [x, y, z]")
                    .with_help(help),
            );
            return None;
        }
        let mut c = [0.0; 3];
        let mut ok = true;
        for (i, e) in a.iter().enumerate() {
            match self.number(what, e) {
                Some(x) => c[i] = x,
                None => ok = false,
            }
        }
        ok.then(|| Located {
            value: DVec3::from_array(c),
            at: self.at(v.span()),
        })
    }

    fn document(&mut self, doc: &DeTable<'_>) -> Option<SemanticsFile> {
        let mut model = None;
        let mut model_key = None;
        let mut objects = Vec::new();
        let mut fps = Vec::new();
        let mut fp_file = None;
        let mut absent = Vec::new();
        let mut frame = None;
        let mut fapu = Vec::new();
        let mut faps = Vec::new();
        let mut lip_contours = Vec::new();
        let mut sections = Vec::new();
        for (k, v) in entries(doc) {
            sections.push((k.get_ref().to_string(), self.at(k.span())));
            match k.get_ref().as_ref() {
                "model" => {
                    model_key = Some(k.span());
                    model = self.model(v, k.span());
                }
                "objects" => objects = self.objects(v),
                "feature_points" => fps = self.feature_points(v),
                "feature_point_file" => {
                    fp_file = self.string(
                        "`feature_point_file`",
                        v,
                        "write the list's path relative to this file, like `\"fps.tsv\"`",
                    )
                }
                "absent" => absent = self.absent(v),
                "frame" => frame = self.frame(v, k.span()),
                "fapu" => fapu = self.fapu(v),
                "faps" => faps = self.faps(v),
                "lip_contours" => lip_contours = self.lip_contours(v),
                _ => self.unknown_key("the semantics file", k, TOP_KEYS),
            }
        }
        if model_key.is_none() {
            self.error(
                Diagnostic::error("the semantics file has no [model] table")
                    .with_code("semantics::missing-key")
                    .with_label(self.file, Span::new(0, 0), "expected [model] with a name")
                    .with_help("add `[model]` with `name = \"…\"` at the top of the file"),
            );
        }
        let objects_table = doc.get("objects").and_then(|v| match v.get_ref() {
            DeValue::Table(t) => Some(t),
            _ => None,
        });
        let skin_written = objects_table.is_some_and(|t| t.contains_key("skin"));
        if !skin_written {
            let span = doc
                .get_key_value("objects")
                .map_or(Span::new(0, 0), |(k, _)| Span::from(k.span()));
            self.error(
                Diagnostic::error("no object has the role `skin`")
                    .with_code("semantics::missing-skin")
                    .with_label(self.file, span, "the skin role is required")
                    .with_help("add `skin = \"<name of the face mesh>\"` to [objects]"),
            );
        }
        // A point cannot be both given and absent.
        for b in &fps {
            if let Some(a) = absent.iter().find(|a: &&AbsentFp| a.id == b.id) {
                self.error(defined_and_absent(b.id, b.id_at, a.id_at));
            }
        }
        Some(SemanticsFile {
            file: self.file,
            path: None,
            model: model?,
            objects,
            feature_points: fps,
            feature_point_file: fp_file,
            absent,
            frame,
            fapu,
            faps,
            lip_contours,
            sections,
        })
    }

    fn model(
        &mut self,
        v: &Spanned<DeValue<'_>>,
        key: std::ops::Range<usize>,
    ) -> Option<ModelInfo> {
        let t = self.table("[model]", v, "write `[model]` followed by `name = \"…\"`")?;
        let mut name = None;
        let mut info = ModelInfo {
            name: Located {
                value: String::new(),
                at: self.at(key.clone()),
            },
            description: None,
            units: None,
            source: None,
            license: None,
        };
        for (k, v) in entries(t) {
            let key_name = k.get_ref().as_ref();
            if !MODEL_KEYS.contains(&key_name) {
                self.unknown_key("[model]", k, MODEL_KEYS);
                continue;
            }
            let what = format!("`model.{key_name}`");
            let Some(s) = self.string(&what, v, "write the text in quotes") else {
                continue;
            };
            match key_name {
                "name" => name = Some(s),
                "description" => info.description = Some(s.value),
                "units" => info.units = Some(s.value),
                "source" => info.source = Some(s.value),
                _ => info.license = Some(s.value),
            }
        }
        match name {
            Some(n) if !n.value.trim().is_empty() => info.name = n,
            Some(n) => {
                self.error(
                    Diagnostic::error("the model name is empty")
                        .with_code("semantics::missing-key")
                        .with_label(n.at.file, n.at.span, "empty")
                        .with_help("give the model a name, like `name = \"my-head\"`"),
                );
                return None;
            }
            None => {
                self.error(
                    Diagnostic::error("[model] has no `name`")
                        .with_code("semantics::missing-key")
                        .with_label(self.file, Span::from(key), "this table needs `name`")
                        .with_help("add `name = \"…\"` to [model]"),
                );
                return None;
            }
        }
        Some(info)
    }

    fn objects(&mut self, v: &Spanned<DeValue<'_>>) -> Vec<ObjectBinding> {
        let mut out = Vec::new();
        let Some(t) = self.table(
            "[objects]",
            v,
            "write `[objects]` followed by `skin = \"…\"`",
        ) else {
            return out;
        };
        let help = "write the scene object's name in quotes (a VRML DEF name, an OBJ o/g name, a glTF node name)";
        for (k, v) in entries(t) {
            let key = k.get_ref().as_ref();
            if key == "extra" {
                let Some(extra) = self.table(
                    "[objects.extra]",
                    v,
                    "write `[objects.extra]` followed by `role = \"object\"` lines",
                ) else {
                    continue;
                };
                for (ek, ev) in entries(extra) {
                    let ename = ek.get_ref().as_ref();
                    if Role::BUILT_IN.contains(&ename) {
                        self.error(
                            Diagnostic::error(format!(
                                "`{ename}` is a built-in role, not an extra one"
                            ))
                            .with_code("semantics::extra-built-in")
                            .with_label(self.file, Span::from(ek.span()), "built-in role")
                            .with_help(format!("move `{ename}` up into [objects]")),
                        );
                        continue;
                    }
                    if let Some(obj) = self.string(&format!("`objects.extra.{ename}`"), ev, help) {
                        out.push(ObjectBinding {
                            role: Role::Extra(ename.to_string()),
                            role_at: self.at(ek.span()),
                            object: obj,
                        });
                    }
                }
                continue;
            }
            if !Role::BUILT_IN.contains(&key) {
                let mut keys: Vec<&str> = Role::BUILT_IN.to_vec();
                keys.push("extra");
                let mut d = Diagnostic::error(format!("unknown role `{key}` in [objects]"))
                    .with_code("semantics::unknown-key")
                    .with_label(self.file, Span::from(k.span()), "unknown role");
                d = match nearest(key, keys.iter().copied()) {
                    Some(s) => d.with_help(format!("did you mean `{s}`?")),
                    None if TOP_KEYS.contains(&key) => d.with_help(misplaced_top_level(key)),
                    None => d.with_help(format!(
                        "the built-in roles are {}; put other roles in [objects.extra]",
                        Role::BUILT_IN.join(", ")
                    )),
                };
                self.error(d);
                continue;
            }
            if let Some(obj) = self.string(&format!("`objects.{key}`"), v, help) {
                out.push(ObjectBinding {
                    role: Role::from_key(key),
                    role_at: self.at(k.span()),
                    object: obj,
                });
            }
        }
        out
    }

    fn feature_points(&mut self, v: &Spanned<DeValue<'_>>) -> Vec<FpBinding> {
        let mut out = Vec::new();
        let Some(t) = self.table(
            "[feature_points]",
            v,
            "write `[feature_points]` followed by `\"2.1\" = { object = \"face\", vertex = 152 }`",
        ) else {
            return out;
        };
        for (k, v) in entries(t) {
            let id_at = self.at(k.span());
            let Some(id) = check_fp_label(k.get_ref(), id_at, &mut self.diags) else {
                continue;
            };
            if let Some(spec) = self.fp_spec(id, v) {
                out.push(FpBinding { id, id_at, spec });
            }
        }
        out
    }

    fn fp_spec(&mut self, id: FpId, v: &Spanned<DeValue<'_>>) -> Option<FpSpec> {
        let form = "write `{ object = \"face\", vertex = 152 }`, `{ object = \"face\", centroid = [1, 2, 3] }` or `{ point = [x, y, z] }`";
        let t = self.table(&format!("feature point {id}"), v, form)?;
        let mut object = None;
        let mut vertex = None;
        let mut centroid = None;
        let mut point = None;
        let mut ok = true;
        for (k, val) in entries(t) {
            let key = k.get_ref().as_ref();
            match key {
                "object" => {
                    object = self.string(
                        &format!("`object` of {id}"),
                        val,
                        "write the scene object's name in quotes",
                    );
                    ok &= object.is_some();
                }
                "vertex" => {
                    vertex = self.index(&format!("`vertex` of {id}"), val);
                    ok &= vertex.is_some();
                }
                "centroid" => {
                    let DeValue::Array(a) = val.get_ref() else {
                        self.wrong_type(
                            &format!("`centroid` of {id}"),
                            val,
                            "an array of vertex indices",
                            "write `centroid = [1, 2, 3]`",
                        );
                        ok = false;
                        continue;
                    };
                    if a.is_empty() {
                        self.error(
                            Diagnostic::error(format!("the centroid of {id} has no vertices"))
                                .with_code("semantics::empty-centroid")
                                .with_label(self.file, Span::from(val.span()), "empty")
                                .with_help("list at least one vertex index"),
                        );
                        ok = false;
                        continue;
                    }
                    let mut vs = Vec::new();
                    for e in a.iter() {
                        match self.index(&format!("`centroid` vertex of {id}"), e) {
                            Some(x) => vs.push(x),
                            None => ok = false,
                        }
                    }
                    centroid = Some((vs, self.at(val.span())));
                }
                "point" => {
                    point = self.vec3(&format!("`point` of {id}"), val);
                    ok &= point.is_some();
                }
                _ => {
                    self.unknown_key(&format!("feature point {id}"), k, FP_KEYS);
                    ok = false;
                }
            }
        }
        if !ok {
            return None;
        }
        let here = Span::from(v.span());
        let conflict = |p: &mut Parser, msg: &str| {
            p.error(
                Diagnostic::error(format!("feature point {id}: {msg}"))
                    .with_code("semantics::fp-form")
                    .with_label(p.file, here, "here")
                    .with_help(form),
            );
        };
        match (object, vertex, centroid, point) {
            (Some(object), Some(vertex), None, None) => Some(FpSpec::Vertex { object, vertex }),
            (Some(object), None, Some((vertices, _)), None) => {
                Some(FpSpec::Centroid { object, vertices })
            }
            (None, None, None, Some(p)) => Some(FpSpec::Point(p)),
            (None, Some(_), _, _) | (None, _, Some(_), _) => {
                conflict(self, "`vertex` and `centroid` need an `object`");
                None
            }
            (Some(_), None, None, _) => {
                conflict(self, "an `object` needs a `vertex` or a `centroid`");
                None
            }
            (None, None, None, None) => {
                conflict(self, "the point is not given");
                None
            }
            _ => {
                conflict(self, "give exactly one of `vertex`, `centroid` or `point`");
                None
            }
        }
    }

    fn absent(&mut self, v: &Spanned<DeValue<'_>>) -> Vec<AbsentFp> {
        let mut out = Vec::new();
        let Some(t) = self.table(
            "[absent]",
            v,
            "write `[absent]` followed by `\"6.1\" = \"the mesh has no tongue\"`",
        ) else {
            return out;
        };
        for (k, val) in entries(t) {
            let id_at = self.at(k.span());
            let Some(id) = check_fp_label(k.get_ref(), id_at, &mut self.diags) else {
                continue;
            };
            if let Some(reason) = self.string(
                &format!("the reason {id} is absent"),
                val,
                "say in quotes why the model lacks this point",
            ) {
                out.push(AbsentFp {
                    id,
                    id_at,
                    reason: reason.value,
                });
            }
        }
        out
    }

    fn frame(
        &mut self,
        v: &Spanned<DeValue<'_>>,
        key: std::ops::Range<usize>,
    ) -> Option<FrameOverride> {
        let t = self.table(
            "[frame]",
            v,
            "write `[frame]` followed by `x = [1, 0, 0]` and `y = [0, 1, 0]`",
        )?;
        let (mut x, mut y, mut origin) = (None, None, None);
        let mut ok = true;
        for (k, val) in entries(t) {
            match k.get_ref().as_ref() {
                "x" => {
                    x = self.vec3("`frame.x`", val);
                    ok &= x.is_some();
                }
                "y" => {
                    y = self.vec3("`frame.y`", val);
                    ok &= y.is_some();
                }
                "origin" => {
                    origin = self.vec3("`frame.origin`", val);
                    ok &= origin.is_some();
                }
                _ => {
                    self.unknown_key("[frame]", k, FRAME_KEYS);
                    ok = false;
                }
            }
        }
        if !ok {
            return None;
        }
        let (Some(x), Some(y)) = (x, y) else {
            self.error(
                Diagnostic::error("[frame] needs both `x` and `y`")
                    .with_code("semantics::missing-key")
                    .with_label(self.file, Span::from(key), "incomplete frame")
                    .with_help("give the face's left as `x` and up as `y`, in world coordinates; z = x × y"),
            );
            return None;
        };
        for axis in [&x, &y] {
            if axis.value.length() < 1e-12 {
                self.error(
                    Diagnostic::error("a frame axis is the zero vector")
                        .with_code("semantics::bad-frame")
                        .with_label(axis.at.file, axis.at.span, "zero length")
                        .with_help("give a direction, like `[1, 0, 0]`"),
                );
                return None;
            }
        }
        let xn = x.value.normalize();
        let yn = y.value.normalize();
        let cos = xn.dot(yn).abs();
        if cos > 0.999 {
            self.error(
                Diagnostic::error("the frame's `x` and `y` are parallel")
                    .with_code("semantics::bad-frame")
                    .with_label(y.at.file, y.at.span, "parallel to x")
                    .with_label(x.at.file, x.at.span, "x")
                    .with_help("`x` points to the face's left, `y` up: they must be perpendicular"),
            );
            return None;
        }
        if cos > 0.02 {
            self.error(
                Diagnostic::warning(format!(
                    "the frame's `x` and `y` are {:.1}° from perpendicular; y is made perpendicular to x",
                    90.0 - cos.acos().to_degrees()
                ))
                .with_code("semantics::frame-not-orthogonal")
                .with_label(y.at.file, y.at.span, "not perpendicular to x")
                .with_help("give perpendicular axes to silence this warning"),
            );
        }
        Some(FrameOverride {
            x,
            y,
            origin,
            at: self.at(key),
        })
    }

    fn fapu(&mut self, v: &Spanned<DeValue<'_>>) -> Vec<FapuOverride> {
        let mut out = Vec::new();
        let Some(t) = self.table("[fapu]", v, "write `[fapu]` followed by `ES0 = 6.2`") else {
            return out;
        };
        for (k, val) in entries(t) {
            let key = k.get_ref().as_ref();
            let kind = match (FAPU_KEYS.contains(&key), fapu_kind(key)) {
                (true, Some(kind)) => kind,
                _ => {
                    self.unknown_key("[fapu]", k, FAPU_KEYS);
                    continue;
                }
            };
            let Some(x) = self.number(&format!("`fapu.{key}`"), val) else {
                continue;
            };
            if x <= 0.0 {
                self.error(
                    Diagnostic::error(format!("`{key}` must be positive"))
                        .with_code("semantics::bad-fapu")
                        .with_label(self.file, Span::from(val.span()), "not positive")
                        .with_help(if kind == FapuKind::Au {
                            "AU is an angle in radians; the standard's is 1e-5".to_string()
                        } else {
                            format!(
                                "{key} is a distance in model units, before the division by 1024"
                            )
                        }),
                );
                continue;
            }
            out.push(FapuOverride {
                kind,
                value: Located {
                    value: x,
                    at: self.at(val.span()),
                },
            });
        }
        out
    }

    fn lip_contours(&mut self, v: &Spanned<DeValue<'_>>) -> Vec<LipContourOverride> {
        let Some(t) = self.table(
            "[lip_contours]",
            v,
            "write `[lip_contours]` followed by `lower_inner = [\"2.5\", \"2.9\", \"2.3\", \"2.8\", \"2.4\"]`",
        ) else {
            return Vec::new();
        };
        entries(t)
            .into_iter()
            .map(|(k, val)| LipContourOverride {
                name: k.get_ref().to_string(),
                at: self.at(val.span()),
                value: to_value(val.get_ref()),
            })
            .collect()
    }

    fn faps(&mut self, v: &Spanned<DeValue<'_>>) -> Vec<FapOverride> {
        let mut out: BTreeMap<u8, FapOverride> = BTreeMap::new();
        let Some(t) = self.table("[faps]", v, "write `[faps.19]` tables, one per FAP") else {
            return Vec::new();
        };
        for (k, val) in entries(t) {
            let key = k.get_ref().as_ref();
            let n = match key.parse::<u8>() {
                Ok(n) if (1..=68).contains(&n) && n.to_string() == key => n,
                _ => {
                    let std = standard();
                    let mut d = Diagnostic::error(format!("`{key}` is not a FAP number"))
                        .with_code("semantics::unknown-fap")
                        .with_label(self.file, Span::from(k.span()), "expected 1 to 68");
                    d = match std.fap_by_name(key) {
                        Some(f) => d.with_help(format!(
                            "{key} is FAP {}: write `[faps.{}]`",
                            f.number, f.number
                        )),
                        None => {
                            d.with_help("FAP override tables are named by number, like `[faps.19]`")
                        }
                    };
                    self.error(d);
                    continue;
                }
            };
            let Some(table) = self.table(
                &format!("`faps.{n}`"),
                val,
                "write the override as a table: `[faps.19]` followed by its fields",
            ) else {
                continue;
            };
            let keys = entries(table)
                .into_iter()
                .map(|(k, _)| (k.get_ref().to_string(), self.at(k.span())))
                .collect();
            out.insert(
                n,
                FapOverride {
                    fap: n,
                    at: self.at(k.span()),
                    value: to_value(val.get_ref()),
                    keys,
                },
            );
        }
        out.into_values().collect()
    }
}

/// A parsed TOML value as a plain `toml::Value` (spans dropped).
fn to_value(v: &DeValue<'_>) -> toml::Value {
    match v {
        DeValue::String(s) => toml::Value::String(s.to_string()),
        DeValue::Integer(i) => match i64::from_str_radix(i.as_str(), i.radix()) {
            Ok(n) => toml::Value::Integer(n),
            // Too large for i64: keep the digits rather than lose the value.
            Err(_) => toml::Value::String(i.to_string()),
        },
        DeValue::Float(f) => toml::Value::Float(f.as_str().parse().unwrap_or(f64::NAN)),
        DeValue::Boolean(b) => toml::Value::Boolean(*b),
        DeValue::Datetime(d) => toml::Value::Datetime(*d),
        DeValue::Array(a) => toml::Value::Array(a.iter().map(|e| to_value(e.get_ref())).collect()),
        DeValue::Table(t) => toml::Value::Table(
            t.iter()
                .map(|(k, v)| (k.get_ref().to_string(), to_value(v.get_ref())))
                .collect(),
        ),
    }
}
