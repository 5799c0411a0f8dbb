//! The `.fap` reader: text to [`FapStream`], with a diagnostic for every problem.

use fdt_diag::{Diagnostic, Diagnostics, FileId, Span};

use crate::stream::{ExpressionFields, FapFrame, FapStream, Header, VisemeFields};
use crate::{EXPRESSION_FIELDS, GRETA_MASK_LEN, MASK_LEN, VISEME_FIELDS};

/// Errors after which the reader stops (a broken stream tends to repeat one mistake per frame).
const MAX_ERRORS: usize = 20;

/// One whitespace-separated token and its byte span in the file.
#[derive(Debug, Clone, Copy)]
struct Token<'a> {
    text: &'a str,
    span: Span,
}

/// A content line (not blank, not a comment).
#[derive(Debug)]
struct Line<'a> {
    /// Span of the line without its end-of-line characters.
    span: Span,
    tokens: Vec<Token<'a>>,
}

impl Line<'_> {
    /// An empty span just after the last token: where a missing value belongs.
    fn end(&self) -> Span {
        let e = self.tokens.last().map_or(self.span.end, |t| t.span.end) as usize;
        Span::new(e, e)
    }
}

/// The content lines of `text`, with comment (`#`) and blank lines left out.
fn lines(text: &str) -> Vec<Line<'_>> {
    let mut out = Vec::new();
    let mut start = 0usize;
    for raw in text.split_inclusive('\n') {
        let body = raw.trim_end_matches(['\n', '\r']);
        let trimmed = body.trim_start();
        if !trimmed.is_empty() && !trimmed.starts_with('#') {
            let mut tokens = Vec::new();
            let mut pos = 0usize;
            for piece in body.split_ascii_whitespace() {
                // split_ascii_whitespace yields subslices in order; find each after the last.
                let off = body[pos..].find(piece).map_or(pos, |i| pos + i);
                pos = off + piece.len();
                tokens.push(Token {
                    text: piece,
                    span: Span::new(start + off, start + pos),
                });
            }
            out.push(Line {
                span: Span::new(start, start + body.len()),
                tokens,
            });
        }
        start += raw.len();
    }
    out
}

struct Reader<'a> {
    file: FileId,
    text: &'a str,
    diags: Diagnostics,
}

impl Reader<'_> {
    fn error(&mut self, code: &str, span: Span, label: &str, message: String, help: &str) {
        let mut d = Diagnostic::error(message)
            .with_code(format!("fap::{code}"))
            .with_label(self.file, span, label);
        if !help.is_empty() {
            d = d.with_help(help);
        }
        self.diags.push(d);
    }

    fn warning(&mut self, code: &str, span: Span, label: &str, message: String, help: &str) {
        let mut d = Diagnostic::warning(message)
            .with_code(format!("fap::{code}"))
            .with_label(self.file, span, label);
        if !help.is_empty() {
            d = d.with_help(help);
        }
        self.diags.push(d);
    }

    fn too_many_errors(&self) -> bool {
        self.diags.error_count() >= MAX_ERRORS
    }

    /// A finite number, or an error naming `what`.
    fn number(&mut self, t: Token<'_>, what: &str) -> Option<f64> {
        match t.text.parse::<f64>() {
            Ok(v) if v.is_finite() => Some(v),
            // `1e999` parses, to infinity: say so rather than call it "not a number".
            Ok(v) if v.is_infinite() && !t.text.to_ascii_lowercase().contains("inf") => {
                self.error(
                    "bad-number",
                    t.span,
                    "too large",
                    format!("{what} `{}` is too large: it overflows to infinity", t.text),
                    "FAP values are finite numbers in FAP units, usually below a few thousand",
                );
                None
            }
            _ => {
                self.error(
                    "bad-number",
                    t.span,
                    "not a number",
                    format!("{what} `{}` is not a number", t.text),
                    "write a decimal number such as `120` or `-35.5`",
                );
                None
            }
        }
    }

    /// A whole number in `lo..=hi`, or an error naming `what`.
    fn integer(&mut self, t: Token<'_>, what: &str, lo: f64, hi: f64) -> Option<u64> {
        let v = self.number(t, what)?;
        if v.fract() != 0.0 || v < lo || v > hi {
            self.error(
                "out-of-range",
                t.span,
                &format!("expected a whole number in {lo}..={hi}"),
                format!("{what} `{}` is not a whole number in {lo}..={hi}", t.text),
                "",
            );
            return None;
        }
        Some(v as u64)
    }

    fn header(&mut self, line: &Line<'_>) -> Option<Header> {
        let t = &line.tokens;
        if t.len() < 4 {
            self.error(
                "header",
                line.span,
                "expected `version name fps nframes`",
                format!(
                    "the header has {} field{}; it needs 4: version, name, frames per second, frame count",
                    t.len(),
                    if t.len() == 1 { "" } else { "s" }
                ),
                "the first line that is not a comment is the header, for example `2.1 joy.fap 25 108`",
            );
            return None;
        }
        let version = t[0];
        if version.text != "2.0" && version.text != "2.1" {
            self.warning(
                "version",
                version.span,
                "unknown version",
                format!(
                    "FAP stream version `{}` is not 2.0 or 2.1; reading it as 2.1",
                    version.text
                ),
                "",
            );
        }
        let name_tokens = &t[1..t.len() - 2];
        let name = match (name_tokens.first(), name_tokens.last()) {
            (Some(a), Some(b)) => self.text[a.span.start as usize..b.span.end as usize].to_string(),
            _ => String::new(),
        };
        let fps_tok = t[t.len() - 2];
        let fps = self.number(fps_tok, "the frame rate");
        let fps = match fps {
            Some(f) if f > 0.0 => Some(f),
            Some(_) => {
                self.error(
                    "bad-fps",
                    fps_tok.span,
                    "must be positive",
                    format!("the frame rate `{}` must be more than 0", fps_tok.text),
                    "the header is `version name fps nframes`; typical rates are 25 or 30",
                );
                None
            }
            None => None,
        };
        let n_tok = t[t.len() - 1];
        let frame_count = self.integer(n_tok, "the frame count", 0.0, 1e12);
        Some(Header {
            version: version.text.to_string(),
            name,
            fps: fps?,
            frame_count: usize::try_from(frame_count?).ok()?,
        })
    }

    /// The mask of one frame; `None` after reporting an error.
    fn mask(&mut self, line: &Line<'_>) -> Option<[bool; MASK_LEN]> {
        let n = line.tokens.len();
        if n != MASK_LEN && n != GRETA_MASK_LEN {
            let span = if n > GRETA_MASK_LEN {
                line.tokens[MASK_LEN].span.join(line.end())
            } else {
                line.end()
            };
            self.error(
                "mask-length",
                span,
                if n < MASK_LEN { "the mask ends here" } else { "extra values" },
                format!("a mask line needs {MASK_LEN} values (one per FAP), this one has {n}"),
                "each frame is a mask line of 68 values 0 or 1, then a data line; check for a missing or merged line",
            );
            return None;
        }
        if n == GRETA_MASK_LEN {
            self.warning(
                "greta-mask",
                line.tokens[MASK_LEN].span,
                "69th mask value ignored",
                format!("the mask line has {GRETA_MASK_LEN} values (the GRETA dialect); the last one is ignored"),
                "the standard mask has 68 values; FAPs 1..=68 are read from the first 68",
            );
        }
        let mut mask = [false; MASK_LEN];
        let mut ok = true;
        for (i, t) in line.tokens.iter().take(MASK_LEN).enumerate() {
            match t.text {
                "0" => {}
                "1" => mask[i] = true,
                _ => {
                    self.error(
                        "bad-mask-value",
                        t.span,
                        "expected 0 or 1",
                        format!("mask value `{}` for FAP {} is not 0 or 1", t.text, i + 1),
                        "1 sends the FAP in this frame, 0 leaves it at its last value",
                    );
                    ok = false;
                }
            }
        }
        ok.then_some(mask)
    }

    /// The data line of a frame with `mask`.
    fn data(&mut self, line: &Line<'_>, mask: &[bool; MASK_LEN]) -> Option<FapFrame> {
        let width = |i: usize| match i {
            0 => VISEME_FIELDS,
            1 => EXPRESSION_FIELDS,
            _ => 1,
        };
        let expected: usize = 1 + (0..MASK_LEN).filter(|&i| mask[i]).map(width).sum::<usize>();
        let n = line.tokens.len();
        if n != expected {
            let sent = mask.iter().filter(|&&m| m).count();
            let mut note = format!(
                "the mask sends {sent} FAP{}: {expected} values with the frame index",
                if sent == 1 { "" } else { "s" }
            );
            if mask[0] || mask[1] {
                note.push_str(" (FAP 1 takes 4 values, FAP 2 takes 6)");
            }
            let span = if n > expected {
                line.tokens[expected].span.join(line.end())
            } else {
                line.end()
            };
            self.error(
                "data-length",
                span,
                if n > expected {
                    "extra values"
                } else {
                    "values missing here"
                },
                format!(
                    "the data line has {n} values, the mask line before it asks for {expected}"
                ),
                &note,
            );
            return None;
        }
        let index = self.integer(line.tokens[0], "the frame index", 0.0, 9.0e15)?;
        let mut frame = FapFrame::empty(index);
        let mut ok = true;
        let mut it = line.tokens[1..].iter().copied();
        for i in (0..MASK_LEN).filter(|&i| mask[i]) {
            match i {
                0 => {
                    let f: Vec<Token<'_>> = it.by_ref().take(VISEME_FIELDS).collect();
                    let s1 = self.integer(f[0], "viseme_select1", 0.0, 14.0);
                    let s2 = self.integer(f[1], "viseme_select2", 0.0, 14.0);
                    let blend = self.blend(f[2], "viseme_blend");
                    let def = self.integer(f[3], "viseme_def", 0.0, 1.0);
                    match (s1, s2, blend, def) {
                        (Some(s1), Some(s2), Some(blend), Some(def)) => {
                            frame.set_viseme(VisemeFields {
                                select1: s1 as u8,
                                select2: s2 as u8,
                                blend,
                                def: def as u8,
                            });
                        }
                        _ => ok = false,
                    }
                }
                1 => {
                    let f: Vec<Token<'_>> = it.by_ref().take(EXPRESSION_FIELDS).collect();
                    let s1 = self.integer(f[0], "expression_select1", 0.0, 6.0);
                    let i1 = self.blend(f[1], "expression_intensity1");
                    let s2 = self.integer(f[2], "expression_select2", 0.0, 6.0);
                    let i2 = self.blend(f[3], "expression_intensity2");
                    let init = self.integer(f[4], "init_face", 0.0, 1.0);
                    let def = self.integer(f[5], "expression_def", 0.0, 1.0);
                    match (s1, i1, s2, i2, init, def) {
                        (Some(s1), Some(i1), Some(s2), Some(i2), Some(init), Some(def)) => {
                            frame.set_expression(ExpressionFields {
                                select1: s1 as u8,
                                intensity1: i1,
                                select2: s2 as u8,
                                intensity2: i2,
                                init_face: init as u8,
                                def: def as u8,
                            });
                        }
                        _ => ok = false,
                    }
                }
                _ => {
                    let Some(t) = it.next() else { break };
                    match self.number(t, &format!("the value of FAP {}", i + 1)) {
                        Some(v) => {
                            frame.set(i as u8 + 1, v);
                        }
                        None => ok = false,
                    }
                }
            }
        }
        ok.then_some(frame)
    }

    /// A blend or intensity: a number, with a warning outside 0..=63.
    fn blend(&mut self, t: Token<'_>, what: &str) -> Option<f64> {
        let v = self.number(t, what)?;
        if !(0.0..=63.0).contains(&v) {
            self.warning(
                "intensity-range",
                t.span,
                "outside 0..=63",
                format!(
                    "{what} `{}` is outside 0..=63; the tables are extrapolated",
                    t.text
                ),
                "",
            );
        }
        Some(v)
    }
}

/// Reads a `.fap` stream.
///
/// `file` is the id under which `text` is registered in the caller's
/// [`fdt_diag::SourceMap`]; every diagnostic points into it. On success the warnings are
/// returned with the stream (the 69-value GRETA mask, an unknown version, frame indices out of
/// order, intensities outside 0..=63); on failure every error found (up to 20).
///
/// ```
/// use fdt_diag::SourceMap;
/// let mut sources = SourceMap::new();
/// let file = sources.add("short.fap", "2.1 x 25 1\n0 0 1\n");
/// let errors = fdt_fap::read(sources.text(file), file).unwrap_err();
/// assert!(sources.render_all(&errors).contains("a mask line needs 68 values"));
/// ```
pub fn read(text: &str, file: FileId) -> Result<(FapStream, Diagnostics), Diagnostics> {
    let mut r = Reader {
        file,
        text,
        diags: Diagnostics::new(),
    };
    let lines = lines(text);
    let Some((head, body)) = lines.split_first() else {
        r.error(
            "empty",
            Span::new(0, text.len()),
            "no header",
            "the FAP stream is empty: no header line".into(),
            "a .fap file starts with `version name fps nframes`, for example `2.1 joy.fap 25 108`",
        );
        return Err(r.diags);
    };
    let header = r.header(head);
    let mut frames = Vec::new();
    let mut pairs = body.chunks(2);
    for pair in pairs.by_ref() {
        if r.too_many_errors() {
            break;
        }
        let Some(mask) = r.mask(&pair[0]) else {
            continue;
        };
        let Some(data) = pair.get(1) else {
            r.error(
                "missing-data",
                pair[0].end(),
                "a data line should follow",
                "the last frame has a mask line but no data line".into(),
                "each frame is two lines: the mask, then the frame index and the masked values",
            );
            break;
        };
        if let Some(frame) = r.data(data, &mask) {
            frames.push((frame, data.tokens[0].span));
        }
    }
    if r.diags.has_errors() {
        return Err(r.diags);
    }
    let Some(header) = header else {
        return Err(r.diags);
    };
    if frames.len() != header.frame_count {
        let n_tok = head.tokens[head.tokens.len() - 1];
        r.error(
            "frame-count",
            n_tok.span,
            "frame count",
            format!(
                "the header announces {} frame{}, the stream has {}",
                header.frame_count,
                if header.frame_count == 1 { "" } else { "s" },
                frames.len()
            ),
            &format!(
                "if the stream is complete, set the header's last field to {}",
                frames.len()
            ),
        );
        return Err(r.diags);
    }
    // XFACE synchronises on the index; streams normally count 0, 1, 2, …
    if let Some((i, (f, span))) = frames
        .iter()
        .enumerate()
        .find(|(i, (f, _))| f.index != *i as u64)
    {
        r.warning(
            "frame-index",
            *span,
            &format!("frame {i} of the file"),
            format!(
                "frame {i} carries the index {}; frames are played in file order",
                f.index
            ),
            "",
        );
    }
    Ok((
        FapStream {
            header,
            frames: frames.into_iter().map(|(f, _)| f).collect(),
        },
        r.diags,
    ))
}
