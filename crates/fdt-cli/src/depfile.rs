//! Make/ninja depfiles: which inputs a build read, in the syntax both tools parse.
//!
//! A depfile is one rule without a recipe, `OUT1 OUT2: IN1 IN2 …`, with spaces escaped as `\ `,
//! `#` as `\#` and `$` as `$$` (the escapes gcc's `-MD` writes, which make and ninja both
//! read). Inputs are listed once each, in the order the build read them. The rule names every
//! output, so with `deps = gcc` ninja records the inputs against the whole edge.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Escapes one path for a depfile.
pub fn escape(path: &Path) -> String {
    let s = path.to_string_lossy();
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            ' ' => out.push_str("\\ "),
            '#' => out.push_str("\\#"),
            '$' => out.push_str("$$"),
            c => out.push(c),
        }
    }
    out
}

/// The depfile text for `outputs` built from `inputs` (duplicates dropped).
///
/// ```
/// use std::path::PathBuf;
/// let text = fdt_build::depfile::render(
///     &[PathBuf::from("out/head.fdt")],
///     &[PathBuf::from("head.wrl"), PathBuf::from("my eyes.wrl"), PathBuf::from("head.wrl")],
/// );
/// assert_eq!(text, "out/head.fdt: \\\n  head.wrl \\\n  my\\ eyes.wrl\n");
/// ```
pub fn render(outputs: &[PathBuf], inputs: &[PathBuf]) -> String {
    let mut text = String::new();
    let outs: Vec<String> = outputs.iter().map(|p| escape(p)).collect();
    text.push_str(&outs.join(" "));
    text.push(':');
    let mut seen: Vec<&PathBuf> = Vec::new();
    for i in inputs {
        if seen.contains(&i) {
            continue;
        }
        seen.push(i);
        let _ = write!(text, " \\\n  {}", escape(i));
    }
    text.push('\n');
    text
}

/// Writes a depfile atomically.
pub fn write(path: &Path, outputs: &[PathBuf], inputs: &[PathBuf]) -> std::io::Result<()> {
    crate::write_atomic(path, render(outputs, inputs).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_make_specials() {
        assert_eq!(escape(Path::new("a b#c$d")), "a\\ b\\#c$$d");
    }

    #[test]
    fn several_outputs_share_one_rule() {
        let t = render(&["a.fdt".into(), "a.json".into()], &["m.obj".into()]);
        assert_eq!(t, "a.fdt a.json: \\\n  m.obj\n");
    }

    #[test]
    fn no_inputs_is_still_a_rule() {
        assert_eq!(render(&["a".into()], &[]), "a:\n");
    }
}
