//! The output formats and how one is chosen: by the file extension or by `--format`.

use std::fmt;
use std::path::Path;
use std::str::FromStr;

/// An output (and `inspect` input) format of fdt-build.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// The project's binary FaceDefTables format (`.fdt`).
    Fdt,
    /// MPEG-4 BIFS-text with a `#VRML V2.0 utf8` header and no PROTOs (`.wrl`).
    Wrl,
    /// MPEG-4 BIFS-text for GPAC (`.bt`): no header line, no PROTOs.
    Bt,
    /// VRML97 that declares the MPEG-4 nodes as PROTOs, for plain VRML97 tools (`--format vrml97`).
    Vrml97,
    /// JSON with the documented, versioned schema (`.json`).
    Json,
    /// Binary glTF 2.0 with morph targets (`.glb`).
    Glb,
    /// glTF 2.0 JSON with morph targets (`.gltf`).
    Gltf,
}

impl Format {
    /// Every format, in the order `--help` lists them.
    pub const ALL: [Format; 7] = [
        Format::Fdt,
        Format::Wrl,
        Format::Bt,
        Format::Vrml97,
        Format::Json,
        Format::Glb,
        Format::Gltf,
    ];

    /// The format an output path asks for by its extension (case-insensitive), if any.
    ///
    /// `.wrl` gives [`Format::Wrl`]; the VRML97 flavour has no extension of its own and is chosen
    /// with `--format vrml97`.
    ///
    /// ```
    /// use fdt_formats::Format;
    /// use std::path::Path;
    /// assert_eq!(Format::from_path(Path::new("out/head.BT")), Some(Format::Bt));
    /// assert_eq!(Format::from_path(Path::new("head.txt")), None);
    /// ```
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "fdt" => Some(Format::Fdt),
            "wrl" => Some(Format::Wrl),
            "bt" => Some(Format::Bt),
            "json" => Some(Format::Json),
            "glb" => Some(Format::Glb),
            "gltf" => Some(Format::Gltf),
            _ => None,
        }
    }

    /// The name used by `--format`.
    pub fn name(self) -> &'static str {
        match self {
            Format::Fdt => "fdt",
            Format::Wrl => "wrl",
            Format::Bt => "bt",
            Format::Vrml97 => "vrml97",
            Format::Json => "json",
            Format::Glb => "glb",
            Format::Gltf => "gltf",
        }
    }

    /// The usual file extension (without the dot).
    pub fn extension(self) -> &'static str {
        match self {
            Format::Vrml97 => "wrl",
            other => other.name(),
        }
    }

    /// True for the formats that are text, which `-o -` may write to standard output.
    pub fn is_text(self) -> bool {
        !matches!(self, Format::Fdt | Format::Glb)
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A `--format` value that names no format.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown output format `{given}`; expected one of fdt, wrl, bt, vrml97, json, glb, gltf")]
pub struct UnknownFormat {
    /// What was given.
    pub given: String,
}

impl FromStr for Format {
    type Err = UnknownFormat;
    /// Parses a `--format` value (case-insensitive); `vrml` is accepted for `wrl`.
    fn from_str(s: &str) -> Result<Format, UnknownFormat> {
        match s.to_ascii_lowercase().as_str() {
            "fdt" => Ok(Format::Fdt),
            "wrl" | "vrml" => Ok(Format::Wrl),
            "bt" => Ok(Format::Bt),
            "vrml97" => Ok(Format::Vrml97),
            "json" => Ok(Format::Json),
            "glb" => Ok(Format::Glb),
            "gltf" => Ok(Format::Gltf),
            _ => Err(UnknownFormat {
                given: s.to_string(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_parses_back() {
        for f in Format::ALL {
            assert_eq!(f.name().parse::<Format>(), Ok(f));
        }
    }

    #[test]
    fn extension_maps_back_except_vrml97() {
        for f in Format::ALL {
            let p = format!("x.{}", f.extension());
            let expect = if f == Format::Vrml97 { Format::Wrl } else { f };
            assert_eq!(Format::from_path(Path::new(&p)), Some(expect));
        }
    }

    #[test]
    fn unknown_names_are_rejected() {
        assert!("obj".parse::<Format>().is_err());
        assert_eq!(Format::from_path(Path::new("noext")), None);
        assert_eq!(Format::from_path(Path::new("a.wrl.gz")), None);
    }
}
