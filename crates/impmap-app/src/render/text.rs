//! Plain-text tables and number formats for the terminal: column alignment ([`render`]) and
//! the short number forms every command prints.

pub use crate::error::{human_numbers, tidy_numbers};

/// Aligns `rows` (the first is the header) into columns separated by two spaces, with a rule
/// under the header: the first `left` columns left-aligned (labels), the rest right-aligned
/// (numbers). Column widths count characters, not bytes.
#[must_use]
pub fn render(rows: &[Vec<String>], left: usize) -> String {
    let cols = rows.iter().map(Vec::len).max().unwrap_or(0);
    let mut width = vec![0; cols];
    for r in rows {
        for (w, c) in width.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let mut out = String::new();
    for (i, r) in rows.iter().enumerate() {
        let mut line = String::new();
        for (k, c) in r.iter().enumerate() {
            if k > 0 {
                line.push_str("  ");
            }
            let pad = width[k] - c.chars().count();
            if k < left {
                line.push_str(c);
                line.extend(std::iter::repeat_n(' ', pad));
            } else {
                line.extend(std::iter::repeat_n(' ', pad));
                line.push_str(c);
            }
        }
        out.push_str(line.trim_end());
        out.push('\n');
        if i == 0 {
            let total: usize = width.iter().sum::<usize>() + 2 * cols.saturating_sub(1);
            out.extend(std::iter::repeat_n('─', total));
            out.push('\n');
        }
    }
    out
}

/// Six significant digits: fixed notation for magnitudes in `[1e-3, 1e6)` (`2.500000`,
/// `0.00123457`), scientific otherwise (`1.00000e-7`), `0` for zero. For tables of matrices
/// whose entries span decades: a small gain never prints as `0.000000`.
#[must_use]
pub fn sig6(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs();
    if (1e-3..1e6).contains(&mag) {
        let digits = (5 - mag.log10().floor() as i32).clamp(0, 8) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.5e}")
    }
}

/// A length in metres in scientific notation, e.g. `1.234e-2`.
#[must_use]
pub fn sci(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3e}")
    } else {
        "—".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_numbers_in_messages_are_shortened() {
        let tiny = format!("h = {} s is too small", 1e-300);
        assert!(tiny.len() > 300);
        assert_eq!(tidy_numbers(&tiny), "h = 1e-300 s is too small");
        let huge = format!("end_time = {}; at most 1e9 steps (line 12)", 1e300);
        assert_eq!(
            tidy_numbers(&huge),
            "end_time = 1e300; at most 1e9 steps (line 12)"
        );
        let plain = "0.0001 s is not a whole multiple of h = 3e-5 s; try 0.00009 – `gains.mass`";
        assert_eq!(tidy_numbers(plain), plain);
    }

    #[test]
    fn numbers_for_people_are_rounded_where_binary_sums_show() {
        let t = format!("h = {} s to {} s (67 steps), ode3, q1 = 0.1", 0.15, 67.0 * 0.15);
        assert_eq!(t, "h = 0.15 s to 10.049999999999999 s (67 steps), ode3, q1 = 0.1");
        assert_eq!(
            human_numbers(&t),
            "h = 0.15 s to 10.05 s (67 steps), ode3, q1 = 0.1"
        );
        assert_eq!(human_numbers("0.30000000000000004."), "0.3.");
        assert_eq!(
            human_numbers(&format!("F = ({}, {}) N", 0.0, -1e300)),
            "F = (0, -1e300) N"
        );
        // A value a user wrote with 15 digits is theirs.
        assert_eq!(human_numbers("3.14159265358979 rad"), "3.14159265358979 rad");
    }

    #[test]
    fn sig6_keeps_six_significant_digits_at_any_magnitude() {
        assert_eq!(sig6(2.5), "2.50000");
        assert_eq!(sig6(1e-7), "1.00000e-7");
        assert_eq!(sig6(0.00123456789), "0.00123457");
        assert_eq!(sig6(-123456.0), "-123456");
        assert_eq!(sig6(3e9), "3.00000e9");
        assert_eq!(sig6(0.0), "0");
    }

    #[test]
    fn columns_align_by_characters() {
        let t = render(
            &[vec!["a".into(), "‖e‖".into()], vec!["long".into(), "1".into()]],
            1,
        );
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines[0], "a     ‖e‖");
        assert_eq!(lines[2], "long    1");
        assert_eq!(lines[1].chars().count(), 9);
    }
}
