//! "Did you mean …?": the closest of a few names to a misspelt one, for messages.
//!
//! Edit distance (Levenshtein, on characters, case-insensitive) over lists of a few dozen
//! names at most — model names, segments, joints, markers — so the quadratic dynamic programme
//! is all it needs; no crate for it.

/// The candidate closest to `name` when it is close enough to be a slip: at most one edit per
/// four characters of the longer name (at least one), and unique at that distance.
pub fn closest<'a, I>(name: &str, candidates: I) -> Option<&'a str>
where
    I: IntoIterator<Item = &'a str>,
{
    let lower = name.to_lowercase();
    let mut best: Option<(usize, &'a str)> = None;
    let mut tie = false;
    for c in candidates {
        let d = distance(&lower, &c.to_lowercase());
        let allowed = (lower.chars().count().max(c.chars().count()) / 4).max(1);
        if d == 0 || d > allowed {
            continue;
        }
        match best {
            Some((bd, _)) if d > bd => {}
            Some((bd, _)) if d == bd => tie = true,
            _ => {
                best = Some((d, c));
                tie = false;
            }
        }
    }
    if tie {
        return None;
    }
    best.map(|(_, c)| c)
}

/// " (did you mean X?)" for [`closest`], or nothing.
pub fn did_you_mean<'a, I>(name: &str, candidates: I) -> String
where
    I: IntoIterator<Item = &'a str>,
{
    closest(name, candidates)
        .map(|c| format!(" (did you mean {c}?)"))
        .unwrap_or_default()
}

/// Levenshtein distance between `a` and `b`, in characters.
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = if ca == cb {
                prev
            } else {
                1 + prev.min(row[j]).min(row[j + 1])
            };
            prev = cur;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_by_hand() {
        assert_eq!(distance("kitten", "sitting"), 3);
        assert_eq!(distance("", "abc"), 3);
        assert_eq!(distance("paper-rigth-leg", "paper-right-leg"), 2);
    }

    #[test]
    fn suggests_a_slip_and_nothing_for_a_stranger() {
        let models = [
            "paper-right-leg",
            "paper-right-leg-cluster",
            "paper-lower-body",
        ];
        assert_eq!(closest("paper-rigth-leg", models), Some("paper-right-leg"));
        assert_eq!(closest("thig", ["pelvis", "thigh", "shank"]), Some("thigh"));
        assert_eq!(closest("elbow", ["pelvis", "thigh", "shank"]), None);
        assert_eq!(closest("thigh", ["thigh"]), None);
    }
}
