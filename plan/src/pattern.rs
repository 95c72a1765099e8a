//! Variable-name patterns, as `log`, `plot` and `connect` in the DSL and `dipc export
//! --variables` take them: `*` matches any run of characters, `?` exactly one; everything else
//! matches itself.

/// Whether `name` matches `pattern` (the whole name).
pub fn glob(pattern: &str, name: &str) -> bool {
    let p: Vec<char> = pattern.chars().collect();
    let n: Vec<char> = name.chars().collect();
    let (mut i, mut j) = (0, 0);
    // The last `*` seen and the name position it was tried at: on a mismatch, let it take one
    // more character (greedy matching with backtracking to the last star only suffices).
    let (mut star, mut mark) = (None, 0);
    while j < n.len() {
        if i < p.len() && (p[i] == '?' || p[i] == n[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some(i);
            mark = j;
            i += 1;
        } else if let Some(s) = star {
            i = s + 1;
            mark += 1;
            j = mark;
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == '*')
}

/// Whether `s` is a pattern rather than one exact name.
pub fn is_glob(s: &str) -> bool {
    s.contains('*') || s.contains('?')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stars_and_question_marks_match_what_they_say_and_nothing_else() {
        assert!(glob("theta*", "theta1"));
        assert!(glob("theta*", "theta"));
        assert!(glob("*_dist", "F_dist"));
        assert!(glob("plant.th?ta1", "plant.theta1"));
        assert!(glob("*a*b*", "xxaxxbxx"));
        assert!(glob("a*b", "ab"));
        assert!(!glob("a*b", "abc"));
        assert!(!glob("theta?", "theta"));
        assert!(!glob("theta1", "theta10"));
        assert!(!glob("?", ""));
        assert!(glob("", ""));
        assert!(!glob("", "x"));
        assert!(is_glob("a*") && is_glob("a?") && !is_glob("plant.theta1"));
    }
}
