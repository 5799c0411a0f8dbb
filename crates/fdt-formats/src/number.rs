//! Printing numbers so that reading them back gives the same bits.
//!
//! Rust's `{}` for `f64` and `f32` prints the shortest decimal that parses back to the same
//! value of that type. Readers of text formats usually parse every number as `f64` and narrow
//! to `f32` afterwards; that two-step rounding could, in principle, pick the neighbouring `f32`
//! for a shortest-`f32` string that lies very near the midpoint between two `f32`s, so the `f32`
//! printer checks the two-step route and falls back to the exact decimal of the `f32` (which
//! both routes read back exactly) when they would disagree.

use std::fmt::Write;

/// Appends an `f64` in shortest round-trip form; non-finite values are written as `0`, since no
/// text format here can carry them (the compiler never produces them).
pub fn push_f64(out: &mut String, x: f64) {
    if x.is_finite() {
        let _ = write!(out, "{x}");
    } else {
        out.push('0');
    }
}

/// Appends an `f32` so that parsing the text as `f32`, or as `f64` then narrowing, gives `x`.
pub fn push_f32(out: &mut String, x: f32) {
    if !x.is_finite() {
        out.push('0');
        return;
    }
    let start = out.len();
    let _ = write!(out, "{x}");
    let back = out[start..].parse::<f64>().map(|v| v as f32);
    if back != Ok(x) {
        out.truncate(start);
        // Every f32 is exactly an f64, and the shortest f64 text of it reads back exactly.
        let _ = write!(out, "{}", f64::from(x));
    }
}

/// A number as a `String` (see [`push_f64`]).
pub fn f64_text(x: f64) -> String {
    let mut s = String::new();
    push_f64(&mut s, x);
    s
}

/// A number as a `String` (see [`push_f32`]).
pub fn f32_text(x: f32) -> String {
    let mut s = String::new();
    push_f32(&mut s, x);
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn integers_print_without_fraction() {
        assert_eq!(f64_text(1.0), "1");
        assert_eq!(f32_text(-2.0), "-2");
        assert_eq!(f64_text(-0.0), "-0");
        assert_eq!(f64_text(f64::NAN), "0");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4096))]
        #[test]
        fn f32_reads_back_both_ways(bits in any::<u32>()) {
            let x = f32::from_bits(bits);
            prop_assume!(x.is_finite());
            let s = f32_text(x);
            prop_assert_eq!(s.parse::<f32>().unwrap().to_bits(), x.to_bits());
            prop_assert_eq!((s.parse::<f64>().unwrap() as f32).to_bits(), x.to_bits());
        }

        #[test]
        fn f64_reads_back(bits in any::<u64>()) {
            let x = f64::from_bits(bits);
            prop_assume!(x.is_finite());
            prop_assert_eq!(f64_text(x).parse::<f64>().unwrap().to_bits(), x.to_bits());
        }
    }
}
