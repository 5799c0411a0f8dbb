//! The batch manifest: which models a batch builds, and into which outputs.
//!
//! A manifest is a TOML file. Paths in it are relative to the manifest's own folder.
//!
//! ```toml
//! [defaults]                 # shared by every model; each key may be overridden per model
//! out_dir = "out"            # where outputs without an explicit path go
//! formats = ["fdt", "json"]  # one output per format: OUT_DIR/NAME.EXT
//! high_level = true          # also compile visemes and expressions (FAPs 1 and 2)
//! # faps = [3, 4, 5]         # only these low-level FAPs
//!
//! [[model]]
//! name = "reference-head"    # optional; default: the mesh's file stem
//! mesh = "models/reference-head/reference-head.wrl"
//! semantics = "models/reference-head/semantics.toml"
//! outputs = ["out/head.fdt"] # optional: explicit output files (format from the extension)
//! ```
//!
//! [`parse_manifest`] turns the text into a [`Batch`], reporting mistakes as diagnostics that point
//! into the manifest. [`Batch::from_pairs`] makes the same from `MODEL SEMANTICS` pairs given on
//! the command line.

use crate::Format;
use fdt_diag::{Diagnostic, Diagnostics, FileId, SourceMap, Span};
use serde::Deserialize;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// One output of a model: a file and the format written into it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputSpec {
    /// The file written.
    pub path: PathBuf,
    /// Its format.
    pub format: Format,
}

/// The per-model options that change the output (and so are part of the cache key).
#[derive(Debug, Clone, PartialEq, Eq, Default, serde::Serialize)]
pub struct ModelOptions {
    /// Only these low-level FAPs (all when `None`).
    pub faps: Option<Vec<u8>>,
    /// Also compile FAPs 1 and 2 (visemes, expressions).
    pub high_level: bool,
}

/// One model of a batch, with every path resolved.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelSpec {
    /// A short name for messages (unique in the batch).
    pub name: String,
    /// The face mesh.
    pub mesh: PathBuf,
    /// Its semantics.toml.
    pub semantics: PathBuf,
    /// The outputs to write (at least one).
    pub outputs: Vec<OutputSpec>,
    /// The options of this model.
    pub options: ModelOptions,
}

/// A list of models to build.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Batch {
    /// The models, in manifest order (the order of the messages of a `-j 1` run).
    pub models: Vec<ModelSpec>,
    /// The manifest file, when the batch came from one (it is an input of the batch's depfile).
    pub manifest: Option<PathBuf>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawDefaults {
    out_dir: Option<String>,
    formats: Option<Vec<String>>,
    high_level: Option<bool>,
    faps: Option<Vec<u8>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    name: Option<toml::Spanned<String>>,
    mesh: toml::Spanned<String>,
    semantics: toml::Spanned<String>,
    outputs: Option<Vec<toml::Spanned<String>>>,
    out_dir: Option<String>,
    formats: Option<Vec<String>>,
    high_level: Option<bool>,
    faps: Option<Vec<u8>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawManifest {
    #[serde(default)]
    defaults: RawDefaults,
    #[serde(default)]
    model: Vec<toml::Spanned<RawModel>>,
}

/// The file stem of a mesh, without a compression suffix (`head.wrl.gz` → `head`).
pub fn mesh_stem(mesh: &Path) -> String {
    let name = mesh.file_name().and_then(|n| n.to_str()).unwrap_or("model");
    let name = name.strip_suffix(".gz").unwrap_or(name);
    match name.rfind('.') {
        Some(i) if i > 0 => name[..i].to_string(),
        _ => name.to_string(),
    }
}

fn parse_formats(names: &[String]) -> Result<Vec<Format>, String> {
    names
        .iter()
        .map(|n| n.parse::<Format>().map_err(|e| e.to_string()))
        .collect()
}

impl Batch {
    /// A batch of `MODEL SEMANTICS` pairs: each model writes `out_dir/STEM.EXT` for each format.
    ///
    /// Fails when two meshes share a stem (their outputs would collide).
    pub fn from_pairs(
        pairs: &[(PathBuf, PathBuf)],
        out_dir: &Path,
        formats: &[Format],
        options: &ModelOptions,
    ) -> Result<Batch, String> {
        let mut seen = BTreeSet::new();
        let mut models = Vec::new();
        for (mesh, semantics) in pairs {
            let name = mesh_stem(mesh);
            if !seen.insert(name.clone()) {
                return Err(format!(
                    "two models are named `{name}`; their outputs in {} would collide (use a manifest with explicit outputs)",
                    out_dir.display()
                ));
            }
            let outputs = formats
                .iter()
                .map(|&format| OutputSpec {
                    path: out_dir.join(format!("{name}.{}", format.extension())),
                    format,
                })
                .collect();
            models.push(ModelSpec {
                name,
                mesh: mesh.clone(),
                semantics: semantics.clone(),
                outputs,
                options: options.clone(),
            });
        }
        Ok(Batch {
            models,
            manifest: None,
        })
    }

    /// Every output file of the batch, in order.
    pub fn all_outputs(&self) -> impl Iterator<Item = &Path> {
        self.models
            .iter()
            .flat_map(|m| m.outputs.iter().map(|o| o.path.as_path()))
    }
}

/// Reads and parses a manifest file, adding its text to `sources`.
///
/// `Err(None)` means the file could not be read (the message is in the `String`).
pub fn load_manifest(
    path: &Path,
    sources: &mut SourceMap,
) -> Result<Batch, Result<Diagnostics, String>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Err(format!("cannot read {}: {e}", path.display())))?;
    let file = sources.add(path.display().to_string(), text.clone());
    let base = path.parent().unwrap_or_else(|| Path::new(""));
    let mut batch = parse_manifest(&text, file, base).map_err(Ok)?;
    batch.manifest = Some(path.to_path_buf());
    Ok(batch)
}

/// Parses manifest text; `file` is its id in the source map and `base` the folder that relative
/// paths are resolved against.
pub fn parse_manifest(text: &str, file: FileId, base: &Path) -> Result<Batch, Diagnostics> {
    let mut diags = Diagnostics::new();
    let raw: RawManifest = match toml::from_str(text) {
        Ok(r) => r,
        Err(e) => {
            let span = e.span().unwrap_or(0..0);
            diags.push(
                Diagnostic::error(format!("invalid manifest: {}", e.message()))
                    .with_code("manifest")
                    .with_label(file, Span::new(span.start, span.end), "here")
                    .with_help("a manifest has a [defaults] table and [[model]] entries with mesh, semantics and optional outputs, formats, out_dir, name, high_level, faps"),
            );
            return Err(diags);
        }
    };
    let d = &raw.defaults;
    let mut models = Vec::new();
    let mut names = BTreeSet::new();
    if raw.model.is_empty() {
        diags.push(
            Diagnostic::error("the manifest lists no models")
                .with_code("manifest")
                .with_label(file, Span::new(0, 0), "in this file")
                .with_help("add a [[model]] table with `mesh` and `semantics`"),
        );
    }
    for entry in &raw.model {
        let entry_span = Span::new(entry.span().start, entry.span().end);
        let m = entry.get_ref();
        let mesh = base.join(m.mesh.get_ref());
        let semantics = base.join(m.semantics.get_ref());
        let name = match &m.name {
            Some(n) => n.get_ref().clone(),
            None => mesh_stem(&mesh),
        };
        let name_span = m
            .name
            .as_ref()
            .map(|n| Span::new(n.span().start, n.span().end))
            .unwrap_or(entry_span);
        if !names.insert(name.clone()) {
            diags.push(
                Diagnostic::error(format!("two models are named `{name}`"))
                    .with_code("manifest")
                    .with_label(file, name_span, "a second model with this name")
                    .with_help("give each [[model]] a unique `name`"),
            );
            continue;
        }
        let options = ModelOptions {
            faps: m.faps.clone().or_else(|| d.faps.clone()),
            high_level: m.high_level.or(d.high_level).unwrap_or(true),
        };
        let mut outputs = Vec::new();
        if let Some(list) = &m.outputs {
            for o in list {
                let path = base.join(o.get_ref());
                match Format::from_path(&path) {
                    Some(format) => outputs.push(OutputSpec { path, format }),
                    None => diags.push(
                        Diagnostic::error(format!(
                            "cannot tell the format of output `{}`",
                            o.get_ref()
                        ))
                        .with_code("manifest")
                        .with_label(file, Span::new(o.span().start, o.span().end), "this output")
                        .with_help("end it in .fdt, .wrl, .bt, .json, .glb or .gltf"),
                    ),
                }
            }
        } else {
            let names = m
                .formats
                .clone()
                .or_else(|| d.formats.clone())
                .unwrap_or_else(|| vec!["fdt".to_string()]);
            match parse_formats(&names) {
                Ok(formats) => {
                    let dir =
                        base.join(m.out_dir.as_deref().or(d.out_dir.as_deref()).unwrap_or("."));
                    for format in formats {
                        outputs.push(OutputSpec {
                            path: dir.join(format!("{name}.{}", format.extension())),
                            format,
                        });
                    }
                }
                Err(e) => diags.push(
                    Diagnostic::error(format!("model `{name}`: {e}"))
                        .with_code("manifest")
                        .with_label(file, entry_span, "in this model"),
                ),
            }
        }
        if outputs.is_empty() && m.outputs.as_ref().is_some_and(|o| o.is_empty()) {
            diags.push(
                Diagnostic::error(format!("model `{name}` has no outputs"))
                    .with_code("manifest")
                    .with_label(file, entry_span, "in this model"),
            );
        }
        models.push(ModelSpec {
            name,
            mesh,
            semantics,
            outputs,
            options,
        });
    }
    // Two models writing one file would race; refuse it up front.
    let mut seen = BTreeSet::new();
    for m in &models {
        for o in &m.outputs {
            if !seen.insert(o.path.clone()) {
                diags.push(
                    Diagnostic::error(format!(
                        "output {} is written by more than one model",
                        o.path.display()
                    ))
                    .with_code("manifest")
                    .with_label(file, Span::new(0, 0), "in this manifest")
                    .with_help("give each model its own outputs"),
                );
            }
        }
    }
    if diags.has_errors() {
        return Err(diags);
    }
    Ok(Batch {
        models,
        manifest: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Batch, (SourceMap, Diagnostics)> {
        let mut sources = SourceMap::new();
        let file = sources.add("m.toml", text);
        parse_manifest(text, file, Path::new("base")).map_err(|d| (sources, d))
    }

    #[test]
    fn defaults_apply_and_models_override() {
        let b = parse(
            "[defaults]\nout_dir = \"out\"\nformats = [\"fdt\", \"json\"]\nhigh_level = false\n\
             [[model]]\nmesh = \"a/head.wrl.gz\"\nsemantics = \"a/s.toml\"\n\
             [[model]]\nname = \"two\"\nmesh = \"b.obj\"\nsemantics = \"b.toml\"\noutputs = [\"x/two.bt\"]\nhigh_level = true\nfaps = [3]\n",
        )
        .unwrap();
        assert_eq!(b.models.len(), 2);
        let a = &b.models[0];
        assert_eq!(a.name, "head");
        assert_eq!(a.mesh, Path::new("base/a/head.wrl.gz"));
        assert_eq!(
            a.outputs,
            vec![
                OutputSpec {
                    path: "base/out/head.fdt".into(),
                    format: Format::Fdt
                },
                OutputSpec {
                    path: "base/out/head.json".into(),
                    format: Format::Json
                },
            ]
        );
        assert!(!a.options.high_level);
        let t = &b.models[1];
        assert_eq!(
            t.outputs,
            vec![OutputSpec {
                path: "base/x/two.bt".into(),
                format: Format::Bt
            }]
        );
        assert_eq!(
            t.options,
            ModelOptions {
                faps: Some(vec![3]),
                high_level: true
            }
        );
    }

    #[test]
    fn unknown_key_points_at_it() {
        let (sources, d) =
            parse("[[model]]\nmesh = \"a.obj\"\nsemantics = \"s.toml\"\nmeshh = 1\n").unwrap_err();
        assert_eq!(d.error_count(), 1);
        let d0 = d.iter().next().unwrap();
        assert!(d0.message.contains("meshh"), "{}", d0.message);
        assert_eq!(sources.location(&d0.labels[0]), "m.toml:4:1");
    }

    #[test]
    fn duplicate_names_and_outputs_are_errors() {
        let (_, d) = parse(
            "[[model]]\nmesh = \"a/h.obj\"\nsemantics = \"s.toml\"\n[[model]]\nmesh = \"b/h.obj\"\nsemantics = \"s.toml\"\n",
        )
        .unwrap_err();
        assert!(
            d.iter()
                .any(|d| d.message.contains("two models are named `h`"))
        );
        let (_, d) = parse(
            "[[model]]\nname = \"a\"\nmesh = \"a.obj\"\nsemantics = \"s\"\noutputs = [\"o.fdt\"]\n[[model]]\nname = \"b\"\nmesh = \"b.obj\"\nsemantics = \"s\"\noutputs = [\"o.fdt\"]\n",
        )
        .unwrap_err();
        assert!(d.iter().any(|d| d.message.contains("more than one model")));
    }

    #[test]
    fn bad_format_and_empty_manifest() {
        let (_, d) =
            parse("[[model]]\nmesh = \"a.obj\"\nsemantics = \"s\"\noutputs = [\"o.txt\"]\n")
                .unwrap_err();
        assert!(
            d.iter()
                .any(|d| d.message.contains("cannot tell the format"))
        );
        let (_, d) = parse("").unwrap_err();
        assert!(d.iter().any(|d| d.message.contains("no models")));
    }

    #[test]
    fn pairs_name_outputs_after_the_mesh() {
        let b = Batch::from_pairs(
            &[("m/face.obj".into(), "m/s.toml".into())],
            Path::new("o"),
            &[Format::Fdt],
            &ModelOptions::default(),
        )
        .unwrap();
        assert_eq!(b.models[0].outputs[0].path, Path::new("o/face.fdt"));
        assert!(
            Batch::from_pairs(
                &[
                    ("a/f.obj".into(), "s".into()),
                    ("b/f.wrl".into(), "s".into())
                ],
                Path::new("o"),
                &[Format::Fdt],
                &ModelOptions::default()
            )
            .is_err()
        );
    }
}
