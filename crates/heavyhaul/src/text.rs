//! Small text helpers for messages.

/// Levenshtein distance between two short strings.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// `"; did you mean `x`?"` when a candidate is close to `word` (or contains it), else `""`.
pub fn did_you_mean(word: &str, candidates: &[&str]) -> String {
    let best = candidates
        .iter()
        .map(|c| {
            let d = edit_distance(word, c);
            let contained = !word.is_empty() && (c.starts_with(word) || word.starts_with(c));
            (if contained { d.min(2) } else { d }, *c)
        })
        .min();
    match best {
        Some((d, c)) if d <= 2.max(word.len() / 3) => format!("; did you mean `{c}`?"),
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("mass_t", "mass_t"), 0);
    }

    #[test]
    fn suggestions() {
        assert!(did_you_mean("mas_t", &["mass_t", "length_m"]).contains("mass_t"));
        assert!(did_you_mean("gradient", &["gradient_permille"]).contains("gradient_permille"));
        assert_eq!(did_you_mean("zzzzzz", &["mass_t"]), "");
    }
}
