//! Byte-level tokenizer of the VRML97 classic encoding.
//!
//! The lexer never allocates: tokens are byte spans into the source, and numbers are scanned
//! straight from the bytes by [`parse_float`] / [`parse_int`]. The parser drives it token by
//! token for structure and calls the number scanners directly inside big `MF*` arrays, which is
//! where nearly all of a mesh file's bytes are.

/// What a token is; its text is `src[start..end]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TokKind {
    /// `{`
    LBrace,
    /// `}`
    RBrace,
    /// `[`
    LBracket,
    /// `]`
    RBracket,
    /// `.` (only meaningful inside `ROUTE a.b TO c.d`).
    Dot,
    /// An identifier or keyword (`DEF`, `TRUE`, `Transform`, `coordIndex`, …).
    Ident,
    /// Something that starts like a number (digits, sign, point); validated when converted.
    Number,
    /// A complete double-quoted string (quotes included in the span).
    Str,
    /// A string whose closing quote is missing (runs to the end of the input).
    UnterminatedStr,
    /// A byte that cannot start any token (`'`, `\`, a control character).
    Bad,
    /// End of input.
    Eof,
}

/// A token: its kind and byte range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Token {
    /// Kind.
    pub kind: TokKind,
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

/// A cursor over the source bytes. Cheap to copy, which is how the parser looks ahead.
#[derive(Debug, Clone, Copy)]
pub struct Lexer<'a> {
    src: &'a [u8],
    pos: usize,
}

/// True for bytes that may not appear anywhere in an identifier (VRML97 §5.6 `IdRestChars`).
#[inline]
fn is_id_excluded(b: u8) -> bool {
    matches!(
        b,
        0..=0x20 | b'"' | b'#' | b'\'' | b',' | b'.' | b'[' | b'\\' | b']' | b'{' | b'}' | 0x7f
    )
}

/// Bytes that may continue a number token: digits, signs, point, exponent and hex letters.
#[inline]
fn is_number_byte(b: u8) -> bool {
    b.is_ascii_alphanumeric() || matches!(b, b'+' | b'-' | b'.')
}

impl<'a> Lexer<'a> {
    /// A lexer at the start of `src`.
    pub fn new(src: &'a str) -> Lexer<'a> {
        Lexer {
            src: src.as_bytes(),
            pos: 0,
        }
    }

    /// The whole source.
    pub fn src(&self) -> &'a [u8] {
        self.src
    }

    /// The byte offset of the cursor.
    pub fn pos(&self) -> usize {
        self.pos
    }

    /// The text of a token (empty when the span is not valid UTF-8 boundaries, which cannot
    /// happen for spans the lexer produced).
    pub fn text(&self, t: Token) -> &'a str {
        std::str::from_utf8(self.src.get(t.start..t.end).unwrap_or(&[])).unwrap_or("")
    }

    /// Skips white space, commas and `#` comments.
    #[inline]
    pub fn skip_ws(&mut self) {
        let src = self.src;
        let mut p = self.pos;
        while let Some(&b) = src.get(p) {
            match b {
                b' ' | b'\t' | b'\n' | b'\r' | b',' => p += 1,
                b'#' => {
                    p += 1;
                    while let Some(&c) = src.get(p) {
                        if c == b'\n' || c == b'\r' {
                            break;
                        }
                        p += 1;
                    }
                }
                _ => break,
            }
        }
        self.pos = p;
    }

    /// The next byte after white space, without consuming it.
    #[inline]
    pub fn peek_byte(&mut self) -> Option<u8> {
        self.skip_ws();
        self.src.get(self.pos).copied()
    }

    /// The next token, without consuming it.
    pub fn peek(&self) -> Token {
        let mut l = *self;
        l.next_token()
    }

    /// Consumes and returns the next token.
    pub fn next_token(&mut self) -> Token {
        self.skip_ws();
        let start = self.pos;
        let Some(&b) = self.src.get(start) else {
            return Token {
                kind: TokKind::Eof,
                start,
                end: start,
            };
        };
        let kind = match b {
            b'{' => TokKind::LBrace,
            b'}' => TokKind::RBrace,
            b'[' => TokKind::LBracket,
            b']' => TokKind::RBracket,
            b'"' => return self.string(start),
            b'0'..=b'9' | b'+' | b'-' => return self.number(start),
            b'.' => {
                if self.src.get(start + 1).is_some_and(u8::is_ascii_digit) {
                    return self.number(start);
                }
                TokKind::Dot
            }
            _ if is_id_excluded(b) => TokKind::Bad,
            _ => {
                let mut p = start + 1;
                while let Some(&c) = self.src.get(p) {
                    if is_id_excluded(c) {
                        break;
                    }
                    p += 1;
                }
                self.pos = p;
                return Token {
                    kind: TokKind::Ident,
                    start,
                    end: p,
                };
            }
        };
        // One-byte tokens; a Bad byte may be the start of a multi-byte character, so step over
        // the whole character to keep spans on character boundaries.
        let mut end = start + 1;
        while end < self.src.len() && (self.src[end] & 0xC0) == 0x80 {
            end += 1;
        }
        self.pos = end;
        Token { kind, start, end }
    }

    fn number(&mut self, start: usize) -> Token {
        let mut p = start + 1;
        while let Some(&c) = self.src.get(p) {
            if !is_number_byte(c) {
                break;
            }
            p += 1;
        }
        self.pos = p;
        Token {
            kind: TokKind::Number,
            start,
            end: p,
        }
    }

    fn string(&mut self, start: usize) -> Token {
        let mut p = start + 1;
        while let Some(&c) = self.src.get(p) {
            match c {
                b'"' => {
                    self.pos = p + 1;
                    return Token {
                        kind: TokKind::Str,
                        start,
                        end: p + 1,
                    };
                }
                b'\\' => p += 2,
                _ => p += 1,
            }
        }
        self.pos = self.src.len();
        Token {
            kind: TokKind::UnterminatedStr,
            start,
            end: self.src.len(),
        }
    }

    /// Scans one number token at the cursor (after white space) without building a [`Token`]:
    /// returns its byte range, or `None` (cursor unchanged) when the next byte cannot start a number.
    #[inline]
    pub fn scan_number(&mut self) -> Option<(usize, usize)> {
        self.skip_ws();
        let start = self.pos;
        let b = *self.src.get(start)?;
        let starts = b.is_ascii_digit()
            || b == b'+'
            || b == b'-'
            || (b == b'.' && self.src.get(start + 1).is_some_and(u8::is_ascii_digit));
        if !starts {
            return None;
        }
        let mut p = start + 1;
        while let Some(&c) = self.src.get(p) {
            if !is_number_byte(c) {
                break;
            }
            p += 1;
        }
        self.pos = p;
        Some((start, p))
    }

    /// One pass over the next number when it is a plain float followed by a delimiter: the
    /// value, cursor moved past it. `None` (cursor after white space only) otherwise; the caller
    /// then takes the checked path ([`Lexer::scan_number`] and [`parse_float`]).
    #[inline]
    pub fn float_fast(&mut self) -> Option<f64> {
        self.skip_ws();
        let rest = self.src.get(self.pos..)?;
        let (v, n) = parse_float_prefix(rest)?;
        if rest.get(n).is_some_and(|&b| is_number_byte(b)) {
            return None;
        }
        self.pos += n;
        Some(v)
    }

    /// Like [`Lexer::float_fast`] for a plain decimal integer of at most 9 digits.
    #[inline]
    pub fn int_fast(&mut self) -> Option<i32> {
        self.skip_ws();
        let rest = self.src.get(self.pos..)?;
        let (neg, mut i) = match rest.first() {
            Some(b'-') => (true, 1),
            _ => (false, 0),
        };
        let first = i;
        let mut v: i32 = 0;
        while let Some(&c) = rest.get(i) {
            let d = c.wrapping_sub(b'0');
            if d > 9 || i - first >= 9 {
                break;
            }
            v = v * 10 + i32::from(d);
            i += 1;
        }
        if i == first || rest.get(i).is_some_and(|&b| is_number_byte(b)) {
            return None;
        }
        self.pos += i;
        Some(if neg { -v } else { v })
    }

    /// Moves the cursor (used to restore a look-ahead copy's position).
    pub fn set_pos(&mut self, pos: usize) {
        self.pos = pos.min(self.src.len());
    }
}

/// Decodes the contents of a string token (without its quotes): `\"` → `"`, `\\` → `\`.
pub fn unescape(quoted: &str) -> String {
    let inner = quoted
        .strip_prefix('"')
        .map(|s| s.strip_suffix('"').unwrap_or(s))
        .unwrap_or(quoted);
    if !inner.contains('\\') {
        return inner.to_string();
    }
    let mut out = String::with_capacity(inner.len());
    let mut chars = inner.chars();
    while let Some(c) = chars.next() {
        if c == '\\' {
            if let Some(n) = chars.next() {
                out.push(n);
            }
        } else {
            out.push(c);
        }
    }
    out
}

/// Powers of ten that are exact in an `f64`.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Parses a VRML float (`[+-]digits[.digits][(e|E)[+-]digits]`, digits on either side of the
/// point); `None` when the bytes are not exactly one such number.
///
/// Correctly rounded: numbers with at most 19 significant digits whose value fits 2^53 and a
/// small exponent are computed exactly with one rounding (Clinger's fast path); the rest go to
/// the standard library.
#[inline]
pub fn parse_float(b: &[u8]) -> Option<f64> {
    match parse_float_prefix(b) {
        Some((v, n)) if n == b.len() => Some(v),
        _ => None,
    }
}

/// Parses the longest prefix of `b` that is a VRML float; returns the value and the number of
/// bytes it took. `None` when no digits start `b` (after an optional sign).
#[inline]
pub fn parse_float_prefix(b: &[u8]) -> Option<(f64, usize)> {
    let mut i = 0;
    let neg = match b.first() {
        Some(b'-') => {
            i = 1;
            true
        }
        Some(b'+') => {
            i = 1;
            false
        }
        _ => false,
    };
    let mut mant: u64 = 0;
    let mut sig = 0u32; // significant digits taken into `mant`
    let mut exp: i32 = 0;
    let mut digits = 0u32;
    let mut exact = true;
    while let Some(&c) = b.get(i) {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        digits += 1;
        if mant == 0 && d == 0 {
            // leading zero: not significant
        } else if sig < 19 {
            mant = mant * 10 + u64::from(d);
            sig += 1;
        } else {
            exact = false;
            exp = exp.saturating_add(1);
        }
        i += 1;
    }
    if b.get(i) == Some(&b'.') {
        let mut j = i + 1;
        let mut frac = 0;
        while let Some(&c) = b.get(j) {
            let d = c.wrapping_sub(b'0');
            if d > 9 {
                break;
            }
            frac += 1;
            if mant == 0 && d == 0 {
                exp = exp.saturating_sub(1);
            } else if sig < 19 {
                mant = mant * 10 + u64::from(d);
                sig += 1;
                exp = exp.saturating_sub(1);
            } else {
                exact = false;
            }
            j += 1;
        }
        // "5." is a number; a lone "." is not.
        if digits + frac > 0 {
            digits += frac;
            i = j;
        }
    }
    if digits == 0 {
        return None;
    }
    if matches!(b.get(i), Some(b'e' | b'E')) {
        let mut j = i + 1;
        let eneg = match b.get(j) {
            Some(b'-') => {
                j += 1;
                true
            }
            Some(b'+') => {
                j += 1;
                false
            }
            _ => false,
        };
        let mut e: i32 = 0;
        let mut edigits = 0;
        while let Some(&c) = b.get(j) {
            if !c.is_ascii_digit() {
                break;
            }
            e = e.saturating_mul(10).saturating_add(i32::from(c - b'0'));
            edigits += 1;
            j += 1;
        }
        // Without exponent digits the `e` is not part of the number.
        if edigits > 0 {
            exp = exp.saturating_add(if eneg { -e } else { e });
            i = j;
        }
    }
    let v = if mant == 0 {
        0.0
    } else if exact && mant < (1u64 << 53) && (-22..=22).contains(&exp) {
        let m = mant as f64;
        if exp >= 0 {
            m * POW10[exp as usize]
        } else {
            m / POW10[(-exp) as usize]
        }
    } else {
        // Rare: long mantissas or big exponents. The syntax is already checked.
        let s = std::str::from_utf8(&b[..i]).ok()?;
        let v = s.parse::<f64>().ok().filter(|v| v.is_finite())?;
        return Some((v, i));
    };
    Some((if neg { -v } else { v }, i))
}

/// Parses a VRML integer: `[+-]digits` or `[+-]0x hexdigits`. Returns it as `i64` so callers can
/// range-check (SFInt32 wants `i32`, SFImage pixels `u32`).
#[inline]
pub fn parse_int(b: &[u8]) -> Option<i64> {
    let (neg, rest) = match b.first() {
        Some(b'-') => (true, &b[1..]),
        Some(b'+') => (false, &b[1..]),
        _ => (false, b),
    };
    if rest.is_empty() {
        return None;
    }
    let mut v: i64 = 0;
    if rest.len() > 2 && rest[0] == b'0' && (rest[1] == b'x' || rest[1] == b'X') {
        for &c in &rest[2..] {
            let d = (c as char).to_digit(16)?;
            v = v.checked_mul(16)?.checked_add(i64::from(d))?;
        }
    } else {
        for &c in rest {
            if !c.is_ascii_digit() {
                return None;
            }
            v = v.checked_mul(10)?.checked_add(i64::from(c - b'0'))?;
        }
    }
    Some(if neg { -v } else { v })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(s: &str) -> Vec<TokKind> {
        let mut l = Lexer::new(s);
        let mut v = Vec::new();
        loop {
            let t = l.next_token();
            v.push(t.kind);
            if t.kind == TokKind::Eof {
                return v;
            }
        }
    }

    #[test]
    fn tokens_and_comments() {
        use TokKind::*;
        assert_eq!(
            kinds("DEF a Transform { # c\n translation 1,2 -3e2 }"),
            vec![
                Ident, Ident, Ident, LBrace, Ident, Number, Number, Number, RBrace, Eof
            ]
        );
        assert_eq!(kinds("\"a\\\"b\" \"open"), vec![Str, UnterminatedStr, Eof]);
        assert_eq!(kinds("a.b"), vec![Ident, Dot, Ident, Eof]);
        assert_eq!(kinds(".5 'x"), vec![Number, Bad, Ident, Eof]);
    }

    #[test]
    fn identifiers_may_hold_signs_and_unicode() {
        let mut l = Lexer::new("a-b+c_ç9 x");
        let t = l.next_token();
        assert_eq!(l.text(t), "a-b+c_ç9");
    }

    #[test]
    fn floats_match_std() {
        for s in [
            "0",
            "1",
            "-1",
            "+2.5",
            ".5",
            "5.",
            "1e3",
            "1E-3",
            "-0.000123",
            "123456789.123456789",
            "3.4028235e38",
            "1e-320",
            "0.1",
            "0.30000000000000004",
            "17976931348623157e292",
            "00012.5000",
            "9007199254740993",
        ] {
            let want: f64 = s.parse().unwrap();
            assert_eq!(parse_float(s.as_bytes()), Some(want), "{s}");
        }
        for s in [
            "", "-", ".", "e5", "1e", "1.2.3", "1x", "--1", "inf", "nan", "1e+",
        ] {
            assert_eq!(parse_float(s.as_bytes()), None, "{s}");
        }
    }

    #[test]
    fn fast_paths_agree_with_the_checked_ones() {
        let mut l = Lexer::new(" 1.5, -2e3 7 1e 0x1F 123456789 1234567890 .5]");
        assert_eq!(l.float_fast(), Some(1.5));
        assert_eq!(l.float_fast(), Some(-2000.0));
        assert_eq!(l.int_fast(), Some(7));
        assert_eq!(l.float_fast(), None, "`1e` is left to the checked path");
        assert_eq!(l.scan_number().map(|(s, e)| e - s), Some(2));
        assert_eq!(l.int_fast(), None, "hex is left to the checked path");
        l.scan_number();
        assert_eq!(l.int_fast(), Some(123_456_789));
        assert_eq!(l.int_fast(), None, "ten digits may overflow");
        l.scan_number();
        assert_eq!(l.float_fast(), Some(0.5));
        assert_eq!(l.float_fast(), None);
        assert_eq!(l.peek_byte(), Some(b']'));
    }

    #[test]
    fn ints_decimal_and_hex() {
        assert_eq!(parse_int(b"-1"), Some(-1));
        assert_eq!(parse_int(b"0xFF"), Some(255));
        assert_eq!(parse_int(b"0xffffffff"), Some(0xffff_ffff));
        assert_eq!(parse_int(b"1.0"), None);
        assert_eq!(parse_int(b"99999999999999999999999"), None);
    }

    #[test]
    fn unescape_quotes() {
        assert_eq!(unescape(r#""a\"b\\c""#), r#"a"b\c"#);
        assert_eq!(unescape(r#""plain""#), "plain");
    }
}
