//! "Did you mean …?" for misspelt variable and instance names.

/// The Levenshtein distance between two strings, counted in characters.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    // One row of the dynamic-programming table at a time.
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let substitution = diagonal + usize::from(ca != cb);
            diagonal = row[j + 1];
            row[j + 1] = substitution.min(row[j] + 1).min(row[j + 1] + 1);
        }
    }
    row[b.len()]
}

/// The candidate nearest to `name`, if one is near enough to be a plausible typo
/// (at most half of the name's length away, and at least 2 edits are allowed).
pub fn nearest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<String> {
    let allowed = (name.chars().count() / 2).max(2);
    candidates
        .into_iter()
        .map(|c| (edit_distance(&name.to_lowercase(), &c.to_lowercase()), c))
        .filter(|(d, _)| *d <= allowed)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(edit_distance("", ""), 0);
        assert_eq!(edit_distance("abc", ""), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("omega", "omgea"), 2);
        assert_eq!(edit_distance("é", "e"), 1);
    }

    #[test]
    fn suggests_only_plausible_names() {
        let names = ["throttle", "omega", "torque", "T_ambient"];
        assert_eq!(nearest("throtle", names).as_deref(), Some("throttle"));
        assert_eq!(nearest("Omega", names).as_deref(), Some("omega"));
        assert_eq!(nearest("t_ambiant", names).as_deref(), Some("T_ambient"));
        assert_eq!(nearest("velocity", names), None);
    }
}
