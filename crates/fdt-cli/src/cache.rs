//! Incremental builds: the content hash of a build's inputs, and the record beside each output.
//!
//! The **build key** of an output is a BLAKE3 hash over everything that decides its bytes: the
//! tool version, the standard tables compiled into the tool, the model options, the output
//! format and the path and content of every file the build read (mesh, Inline'd files,
//! semantics, feature point lists). It is stored twice:
//!
//! * in a sidecar `OUT.fdt-build.json` next to every output ([`sidecar_path`]), a [`Record`]
//!   holding the key, the list of inputs with their content hashes, and the hash of the output
//!   bytes;
//! * for `.fdt` outputs also in the file's header (`input_hash`), so a `.fdt` carries its own
//!   provenance.
//!
//! An output is **fresh** ([`is_fresh`]) only when the sidecar parses, every input it lists still
//! has the recorded content, the key recomputed from those inputs matches, the output's bytes
//! hash to the recorded value and (for `.fdt`) the header holds the same key. Any doubt means a
//! rebuild, so no stale output survives: an edited input, a new tool version, an output touched
//! by hand or written by another command all rebuild.

use crate::Format;
use crate::manifest::{ModelOptions, OutputSpec};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The version of the sidecar schema.
pub const RECORD_VERSION: u32 = 1;

/// One input file and the BLAKE3 hash of its content (hex).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputHash {
    /// The path as the build read it.
    pub path: PathBuf,
    /// Hex BLAKE3 of the content.
    pub blake3: String,
}

/// The sidecar record of one output (`OUT.fdt-build.json`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Record {
    /// Always `"fdt-build/record"`.
    pub schema: String,
    /// [`RECORD_VERSION`].
    pub version: u32,
    /// The tool that wrote the output.
    pub tool: String,
    /// Hex build key.
    pub key: String,
    /// Hex BLAKE3 of the output file.
    pub output_blake3: String,
    /// Every file the build read.
    pub inputs: Vec<InputHash>,
}

/// The sidecar of an output: `OUT` + `.fdt-build.json`.
pub fn sidecar_path(output: &Path) -> PathBuf {
    let mut s = output.as_os_str().to_owned();
    s.push(".fdt-build.json");
    PathBuf::from(s)
}

/// Hex of a 32-byte hash.
pub fn hex(bytes: &[u8; 32]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Hashes the content of each file; fails with a message when one cannot be read.
pub fn hash_inputs(paths: &[PathBuf]) -> Result<Vec<InputHash>, String> {
    let mut out: Vec<InputHash> = Vec::new();
    for p in paths {
        if out.iter().any(|i| &i.path == p) {
            continue;
        }
        let blake3 = hash_file(p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
        out.push(InputHash {
            path: p.clone(),
            blake3,
        });
    }
    Ok(out)
}

/// Hex BLAKE3 of a file's content, read in pieces (a dense model's files run to gigabytes).
pub fn hash_file(path: &Path) -> std::io::Result<String> {
    let mut h = blake3::Hasher::new();
    h.update_reader(std::fs::File::open(path)?)?;
    Ok(h.finalize().to_hex().to_string())
}

/// The build key of one output from its hashed inputs.
pub fn build_key(inputs: &[InputHash], options: &ModelOptions, format: Format) -> [u8; 32] {
    let mut h = blake3::Hasher::new();
    // Length-prefixed fields, so that no two different inputs concatenate alike.
    let mut field = |b: &[u8]| {
        h.update(&(b.len() as u64).to_le_bytes());
        h.update(b);
    };
    field(b"fdt-build build key v1");
    field(crate::TOOL_VERSION.as_bytes());
    for (name, text) in fdt_semantics::standard::embedded_sources() {
        field(name.as_bytes());
        field(text.as_bytes());
    }
    field(
        serde_json::to_string(options)
            .unwrap_or_default()
            .as_bytes(),
    );
    field(format.name().as_bytes());
    // Sorted, so the key does not depend on the order the front ends read files in.
    let mut sorted: Vec<&InputHash> = inputs.iter().collect();
    sorted.sort_by(|a, b| a.path.cmp(&b.path));
    for i in sorted {
        field(i.path.to_string_lossy().as_bytes());
        field(i.blake3.as_bytes());
    }
    *h.finalize().as_bytes()
}

/// Writes the sidecar record of an output as it is now on disk (its hash is read from it).
pub fn write_record(output: &Path, key: &[u8; 32], inputs: &[InputHash]) -> std::io::Result<()> {
    let record = Record {
        schema: "fdt-build/record".to_string(),
        version: RECORD_VERSION,
        tool: crate::TOOL_VERSION.to_string(),
        key: hex(key),
        output_blake3: hash_file(output)?,
        inputs: inputs.to_vec(),
    };
    let mut text = serde_json::to_string_pretty(&record).map_err(std::io::Error::other)?;
    text.push('\n');
    crate::write_atomic(&sidecar_path(output), text.as_bytes())
}

/// Reads the sidecar of an output, if it exists and parses.
pub fn read_record(output: &Path) -> Option<Record> {
    let text = std::fs::read_to_string(sidecar_path(output)).ok()?;
    let r: Record = serde_json::from_str(&text).ok()?;
    (r.schema == "fdt-build/record" && r.version == RECORD_VERSION).then_some(r)
}

/// Whether an output is up to date; on `Some`, the inputs the last build read (for depfiles).
///
/// `required` are inputs that must appear in the record whatever it says (the mesh and the
/// semantics named by the batch), so a record of another model never passes.
pub fn is_fresh(
    output: &OutputSpec,
    options: &ModelOptions,
    required: &[&Path],
) -> Option<Vec<InputHash>> {
    let record = read_record(&output.path)?;
    if required
        .iter()
        .any(|r| !record.inputs.iter().any(|i| i.path == *r))
    {
        return None;
    }
    let paths: Vec<PathBuf> = record.inputs.iter().map(|i| i.path.clone()).collect();
    let now = hash_inputs(&paths).ok()?;
    if now != record.inputs {
        return None;
    }
    let key = build_key(&now, options, output.format);
    if hex(&key) != record.key {
        return None;
    }
    if hash_file(&output.path).ok()? != record.output_blake3 {
        return None;
    }
    if output.format == Format::Fdt {
        let mut head = [0u8; fdt_table::format::HEADER_SIZE];
        std::io::Read::read_exact(&mut std::fs::File::open(&output.path).ok()?, &mut head).ok()?;
        let header = fdt_table::read_fdt_header(&head).ok()?;
        if header.input_hash != key {
            return None;
        }
    }
    Some(now)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_changes_with_every_part() {
        let a = vec![InputHash {
            path: "a".into(),
            blake3: "1".into(),
        }];
        let b = vec![InputHash {
            path: "a".into(),
            blake3: "2".into(),
        }];
        let o = ModelOptions {
            faps: None,
            high_level: true,
        };
        let o2 = ModelOptions {
            faps: Some(vec![3]),
            high_level: true,
        };
        let k = build_key(&a, &o, Format::Fdt);
        assert_eq!(k, build_key(&a, &o, Format::Fdt));
        assert_ne!(k, build_key(&b, &o, Format::Fdt));
        assert_ne!(k, build_key(&a, &o2, Format::Fdt));
        assert_ne!(k, build_key(&a, &o, Format::Json));
    }

    #[test]
    fn key_ignores_input_order() {
        let x = InputHash {
            path: "x".into(),
            blake3: "1".into(),
        };
        let y = InputHash {
            path: "y".into(),
            blake3: "2".into(),
        };
        let o = ModelOptions::default();
        assert_eq!(
            build_key(&[x.clone(), y.clone()], &o, Format::Fdt),
            build_key(&[y, x], &o, Format::Fdt)
        );
    }

    #[test]
    fn record_round_trip_and_freshness() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("in.txt");
        std::fs::write(&input, "one").unwrap();
        let out = OutputSpec {
            path: dir.path().join("o.json"),
            format: Format::Json,
        };
        let opts = ModelOptions::default();
        let inputs = hash_inputs(std::slice::from_ref(&input)).unwrap();
        let key = build_key(&inputs, &opts, Format::Json);
        std::fs::write(&out.path, "{}").unwrap();
        write_record(&out.path, &key, &inputs).unwrap();
        assert!(is_fresh(&out, &opts, &[&input]).is_some());
        // A record of other inputs does not vouch for this model.
        assert!(is_fresh(&out, &opts, &[Path::new("other")]).is_none());
        // Other options, an edited input or an edited output: stale.
        assert!(
            is_fresh(
                &out,
                &ModelOptions {
                    faps: Some(vec![3]),
                    high_level: false
                },
                &[]
            )
            .is_none()
        );
        std::fs::write(&out.path, "{ }").unwrap();
        assert!(is_fresh(&out, &opts, &[]).is_none());
        std::fs::write(&out.path, "{}").unwrap();
        std::fs::write(&input, "two").unwrap();
        assert!(is_fresh(&out, &opts, &[]).is_none());
        std::fs::remove_file(&input).unwrap();
        assert!(is_fresh(&out, &opts, &[]).is_none());
    }

    #[test]
    fn sidecar_is_next_to_output() {
        assert_eq!(
            sidecar_path(Path::new("o/x.fdt")),
            Path::new("o/x.fdt.fdt-build.json")
        );
    }
}
