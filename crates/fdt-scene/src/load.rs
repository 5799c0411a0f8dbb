//! Reading a model file of any supported format, chosen by its name (or, failing that, by its
//! first bytes).

use crate::{LoadError, LoadResult};
use fdt_diag::{Diagnostic, Diagnostics, SourceMap, Span};
use std::io::Read;
use std::path::Path;

/// The input formats fdt-build reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// VRML97, plain or gzip-compressed (`.wrl`, `.wrl.gz`, `.wrz`, `.vrml`).
    Vrml,
    /// Wavefront OBJ (`.obj`).
    Obj,
    /// glTF 2.0 (`.gltf`, `.glb`).
    Gltf,
}

impl Format {
    /// The format a file name says, if any.
    pub fn from_path(path: &Path) -> Option<Format> {
        if crate::vrml::is_vrml_path(path) {
            return Some(Format::Vrml);
        }
        let ext = path.extension()?.to_string_lossy().to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(Format::Obj),
            "gltf" | "glb" => Some(Format::Gltf),
            _ => None,
        }
    }

    /// The format the first bytes of a file show (`#VRML`, gzip, `glTF` binary magic, JSON).
    pub fn sniff(head: &[u8]) -> Option<Format> {
        if head.starts_with(b"#VRML") || crate::vrml::input::is_gzip(head) {
            Some(Format::Vrml)
        } else if head.starts_with(b"glTF")
            || head.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'{')
        {
            Some(Format::Gltf)
        } else {
            None
        }
    }
}

/// Loads a model: VRML97 (`.wrl`, `.wrl.gz`, `.wrz`, `.vrml`), OBJ (`.obj`) or glTF
/// (`.gltf`, `.glb`). An unknown extension is resolved by looking at the file's first bytes.
///
/// ```
/// # let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("empty.wrl");
/// std::fs::write(&path, "#VRML V2.0 utf8\nGroup {}\n").unwrap();
/// let mut sources = fdt_diag::SourceMap::new();
/// let (scene, _) = fdt_scene::load::load(&path, &mut sources).unwrap();
/// assert_eq!(scene.roots.len(), 1);
/// ```
pub fn load(path: &Path, sources: &mut SourceMap) -> LoadResult {
    let format = match Format::from_path(path) {
        Some(f) => f,
        None => {
            let mut head = [0u8; 64];
            let n = std::fs::File::open(path)
                .and_then(|mut f| f.read(&mut head))
                .map_err(|e| LoadError::Io {
                    path: path.to_path_buf(),
                    message: e.to_string(),
                })?;
            match Format::sniff(&head[..n]) {
                Some(f) => f,
                None => {
                    let file = sources.add(path.display().to_string(), String::new());
                    let mut d = Diagnostics::new();
                    d.push(
                        Diagnostic::error(format!("unknown model format: `{}`", path.display()))
                            .with_code("load::format")
                            .with_label(file, Span::new(0, 0), "cannot tell the format")
                            .with_help("use a .wrl, .wrl.gz, .wrz, .obj, .gltf or .glb file"),
                    );
                    return Err(LoadError::Invalid(d));
                }
            }
        }
    };
    match format {
        Format::Vrml => crate::vrml::read(path, sources),
        Format::Obj => crate::obj::read(path, sources),
        Format::Gltf => crate::gltf_in::read(path, sources),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_by_name() {
        for (n, f) in [
            ("a.wrl", Some(Format::Vrml)),
            ("a.WRL.GZ", Some(Format::Vrml)),
            ("a.wrz", Some(Format::Vrml)),
            ("a.vrml", Some(Format::Vrml)),
            ("a.obj", Some(Format::Obj)),
            ("a.glb", Some(Format::Gltf)),
            ("a.gltf", Some(Format::Gltf)),
            ("a.gz", None),
            ("a", None),
        ] {
            assert_eq!(Format::from_path(Path::new(n)), f, "{n}");
        }
    }

    #[test]
    fn dispatches_by_extension_then_content() {
        let dir = tempfile::tempdir().unwrap();
        let mut sources = SourceMap::new();
        let obj = dir.path().join("face.obj");
        std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        let (scene, _) = load(&obj, &mut sources).unwrap();
        assert_eq!(scene.meshes[0].positions.len(), 3);
        // A VRML file with an extension that says nothing is recognised by its header.
        let odd = dir.path().join("face.model");
        std::fs::write(&odd, "#VRML V2.0 utf8\nDEF Root Group { }\n").unwrap();
        let (scene, _) = load(&odd, &mut sources).unwrap();
        assert!(scene.find_node("Root").is_some());
        let unknown = dir.path().join("face.txt");
        std::fs::write(&unknown, "hello").unwrap();
        match load(&unknown, &mut sources) {
            Err(LoadError::Invalid(d)) => assert_eq!(d.0[0].code.as_deref(), Some("load::format")),
            other => panic!("{other:?}"),
        }
        match load(&dir.path().join("missing.wrl"), &mut sources) {
            Err(LoadError::Io { .. }) => {}
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn formats_by_content() {
        assert_eq!(Format::sniff(b"#VRML V2.0 utf8"), Some(Format::Vrml));
        assert_eq!(Format::sniff(&[0x1f, 0x8b, 8]), Some(Format::Vrml));
        assert_eq!(Format::sniff(b"glTF\x02\0\0\0"), Some(Format::Gltf));
        assert_eq!(Format::sniff(b"  {\"asset\":{}}"), Some(Format::Gltf));
        assert_eq!(Format::sniff(b"v 1 2 3"), None);
    }
}
