//! Decoding file bytes as UTF-8 text, with a diagnostic that points at the first bad byte.
//!
//! Every text format fdt-build reads (VRML97, OBJ, `semantics.toml`, feature point lists, `.fap`)
//! is UTF-8. A file saved in another encoding should not stop the build with an operating-system
//! message and no location: [`decode_utf8`] keeps the text (invalid bytes become U+FFFD, so the
//! offsets before the first bad byte do not move) and says where the first bad byte is and which
//! encoding the file probably has, for a hint that tells the user what to do.

use crate::{Diagnostic, FileId, Span};

/// How many leading bytes the encoding guess looks at.
const SNIFF_LEN: usize = 512;

/// The encoding a non-UTF-8 file most likely has, guessed from its bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// UTF-16, little-endian (a `FF FE` byte-order mark, or ASCII with every second byte 0).
    Utf16Le,
    /// UTF-16, big-endian (a `FE FF` byte-order mark, or 0 before every ASCII byte).
    Utf16Be,
    /// An 8-bit text encoding such as Latin-1 or Windows-1252.
    Latin1,
    /// Not text at all (NUL and control bytes).
    Binary,
}

/// Where and why bytes are not valid UTF-8.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NotUtf8 {
    /// Byte offset of the first invalid byte, in the file and in the decoded text alike.
    pub offset: usize,
    /// The byte at `offset`.
    pub byte: u8,
    /// The encoding the bytes look like.
    pub guess: Encoding,
}

/// Decodes `bytes` as UTF-8.
///
/// Returns the text and, when the bytes are not valid UTF-8, where the first bad byte is. The
/// text is then the lossy decoding (each invalid sequence replaced by U+FFFD), so a diagnostic
/// can still show the file's lines.
///
/// ```
/// use fdt_diag::{Encoding, decode_utf8};
/// let (text, bad) = decode_utf8(b"name = \"Andr\xe9\"\n");
/// let bad = bad.unwrap();
/// assert_eq!((bad.offset, bad.byte, bad.guess), (12, 0xE9, Encoding::Latin1));
/// assert!(text.starts_with("name = \"Andr\u{FFFD}"));
/// assert_eq!(decode_utf8(b"ok").1, None);
/// ```
pub fn decode_utf8(bytes: &[u8]) -> (String, Option<NotUtf8>) {
    match std::str::from_utf8(bytes) {
        Ok(s) => (s.to_string(), None),
        Err(e) => {
            let offset = e.valid_up_to();
            let bad = NotUtf8 {
                offset,
                byte: bytes.get(offset).copied().unwrap_or(0),
                guess: guess_encoding(bytes),
            };
            (String::from_utf8_lossy(bytes).into_owned(), Some(bad))
        }
    }
}

/// Guesses the encoding of bytes that are not UTF-8.
fn guess_encoding(bytes: &[u8]) -> Encoding {
    if bytes.starts_with(&[0xFF, 0xFE]) {
        return Encoding::Utf16Le;
    }
    if bytes.starts_with(&[0xFE, 0xFF]) {
        return Encoding::Utf16Be;
    }
    let head = &bytes[..bytes.len().min(SNIFF_LEN)];
    let zeros_at = |parity: usize| {
        head.iter()
            .enumerate()
            .filter(|(i, b)| i % 2 == parity && **b == 0)
            .count()
    };
    let (even, odd) = (zeros_at(0), zeros_at(1));
    let pairs = head.len() / 2;
    // ASCII text in UTF-16 has a zero in most code units, always on the same side.
    if pairs > 0 && odd * 2 > pairs && even * 8 < pairs {
        return Encoding::Utf16Le;
    }
    if pairs > 0 && even * 2 > pairs && odd * 8 < pairs {
        return Encoding::Utf16Be;
    }
    let control = head
        .iter()
        .filter(|&&b| b < 0x20 && !matches!(b, b'\n' | b'\r' | b'\t' | 0x0C))
        .count();
    if control * 20 > head.len() || head.contains(&0) {
        Encoding::Binary
    } else {
        Encoding::Latin1
    }
}

impl NotUtf8 {
    /// An error pointing at the first bad byte of `file` (which must hold the text
    /// [`decode_utf8`] returned), with a hint for the guessed encoding.
    ///
    /// `what` names the file in the message (`"the semantics file"`), `format` the format whose
    /// files are UTF-8 (`"semantics.toml files"`), and `code` is the diagnostic's code.
    ///
    /// ```
    /// use fdt_diag::{SourceMap, decode_utf8};
    /// let (text, bad) = decode_utf8(b"[model]\nname = \"Andr\xe9\"\n");
    /// let mut sources = SourceMap::new();
    /// let file = sources.add("s.toml", text);
    /// let d = bad.unwrap().diagnostic(file, "semantics::utf8", "the semantics file", "semantics.toml files");
    /// let shown = sources.render(&d);
    /// assert!(shown.contains("s.toml:2:13"), "{shown}");
    /// assert!(shown.contains("Latin-1"), "{shown}");
    /// ```
    pub fn diagnostic(&self, file: FileId, code: &str, what: &str, format: &str) -> Diagnostic {
        // The lossy text has the 3-byte U+FFFD where the bad byte was.
        let span = Span::new(self.offset, self.offset + '\u{FFFD}'.len_utf8());
        let (label, help) = match self.guess {
            Encoding::Utf16Le | Encoding::Utf16Be => (
                "the file is UTF-16".to_string(),
                format!("{format} are UTF-8: save the file as UTF-8 (without a byte-order mark)"),
            ),
            Encoding::Latin1 => {
                let latin = if self.byte >= 0xA0 {
                    format!(" (`{}` in Latin-1)", char::from(self.byte))
                } else {
                    String::new()
                };
                (
                    format!("byte 0x{:02X}{latin} is not UTF-8", self.byte),
                    format!(
                        "{format} are UTF-8: the file looks like Latin-1 or Windows-1252; save it as UTF-8"
                    ),
                )
            }
            Encoding::Binary => (
                format!("byte 0x{:02X} is not text", self.byte),
                format!(
                    "{format} are UTF-8 text: this looks like a binary file; is it the right file?"
                ),
            ),
        };
        Diagnostic::error(format!("{what} is not valid UTF-8"))
            .with_code(code)
            .with_label(file, span, label)
            .with_help(help)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SourceMap;

    #[test]
    fn valid_text_has_no_problem() {
        assert_eq!(decode_utf8("héllo\n".as_bytes()), ("héllo\n".into(), None));
        assert_eq!(decode_utf8(b""), (String::new(), None));
    }

    #[test]
    fn first_bad_byte_is_found() {
        let (text, bad) = decode_utf8(b"a\nb\xff\xfec");
        let bad = bad.unwrap();
        assert_eq!(bad.offset, 3);
        assert_eq!(bad.byte, 0xFF);
        assert_eq!(&text[..3], "a\nb");
        assert!(text.is_char_boundary(bad.offset + 3));
    }

    #[test]
    fn truncated_sequence_at_the_end() {
        // `é` is C3 A9; the file ends after C3.
        let (_, bad) = decode_utf8(b"abc\xc3");
        assert_eq!(bad.unwrap().offset, 3);
    }

    #[test]
    fn encodings_are_guessed() {
        let utf16le: Vec<u8> = "\u{FEFF}[model]\n"
            .encode_utf16()
            .flat_map(u16::to_le_bytes)
            .collect();
        assert_eq!(decode_utf8(&utf16le).1.unwrap().guess, Encoding::Utf16Le);
        let utf16be: Vec<u8> = "\u{FEFF}[model]\n"
            .encode_utf16()
            .flat_map(u16::to_be_bytes)
            .collect();
        assert_eq!(decode_utf8(&utf16be).1.unwrap().guess, Encoding::Utf16Be);
        // Without a byte-order mark, by where the zeros are.
        let no_bom: Vec<u8> = "[model]\nname = \"é\"\n"
            .encode_utf16()
            .flat_map(u16::to_le_bytes)
            .collect();
        assert_eq!(decode_utf8(&no_bom).1.unwrap().guess, Encoding::Utf16Le);
        assert_eq!(
            decode_utf8(b"name = \"Jos\xe9\"").1.unwrap().guess,
            Encoding::Latin1
        );
        assert_eq!(
            decode_utf8(b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR")
                .1
                .unwrap()
                .guess,
            Encoding::Binary
        );
    }

    #[test]
    fn diagnostic_points_at_the_byte_with_a_hint() {
        let (text, bad) = decode_utf8(b"line one\nname = \"Jos\xe9\"\n");
        let mut m = SourceMap::new();
        let f = m.add("s.toml", text);
        let d = bad
            .unwrap()
            .diagnostic(f, "x::utf8", "the file", "these files");
        assert!(d.is_error());
        let shown = m.render(&d);
        assert!(shown.contains("s.toml:2:12"), "{shown}");
        assert!(
            shown.contains("byte 0xE9 (`é` in Latin-1) is not UTF-8"),
            "{shown}"
        );
        assert!(shown.contains("save it as UTF-8"), "{shown}");
    }
}
