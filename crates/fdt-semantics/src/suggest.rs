//! "Did you mean …?" for misspelt keys and names.

/// The candidate closest to `word`, if it is close enough to be a plausible typo.
///
/// Close enough: a Damerau–Levenshtein distance of at most a third of the word's length (at
/// least 1), or a case-insensitive match.
pub fn nearest<'a, I>(word: &str, candidates: I) -> Option<&'a str>
where
    I: IntoIterator<Item = &'a str>,
{
    let lower = word.to_lowercase();
    let mut best: Option<(usize, &'a str)> = None;
    for c in candidates {
        if c.to_lowercase() == lower {
            return Some(c);
        }
        let d = strsim::damerau_levenshtein(&lower, &c.to_lowercase());
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    let limit = (word.chars().count() / 3).max(1);
    best.filter(|(d, _)| *d <= limit).map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::nearest;

    #[test]
    fn finds_typos_and_rejects_far_words() {
        let keys = ["skin", "left_eye", "right_eye", "tongue"];
        assert_eq!(nearest("left_eey", keys), Some("left_eye"));
        assert_eq!(nearest("Tongue", keys), Some("tongue"));
        assert_eq!(nearest("skn", keys), Some("skin"));
        assert_eq!(nearest("jacket", keys), None);
        assert_eq!(nearest("x", std::iter::empty()), None);
    }
}
