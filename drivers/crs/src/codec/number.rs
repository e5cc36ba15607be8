//! The controller's fixed-width, explicitly signed numbers. Readers are
//! strict about the shape, so that a dropped or garbled digit fails to parse
//! instead of reading as a different valid number.

/// `[+-]` followed by exactly `digits` digits, e.g. `-0000000114`.
pub fn parse_fixed_int(s: &str, digits: usize) -> Option<i64> {
    let (sign, rest) = split_sign(s)?;
    if rest.len() != digits || !rest.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    rest.parse::<i64>().ok().map(|v| sign * v)
}

/// `[+-]` followed by exactly `int` digits, a point and `frac` digits, e.g.
/// `+000.0150`; `int = None` accepts any number (at least one) of integer digits.
pub fn parse_fixed_decimal(s: &str, int: Option<usize>, frac: usize) -> Option<f64> {
    let (sign, rest) = split_sign(s)?;
    let (i, f) = rest.split_once('.')?;
    let int_ok = match int {
        Some(n) => i.len() == n,
        None => !i.is_empty(),
    };
    if !int_ok || f.len() != frac {
        return None;
    }
    if !i.bytes().chain(f.bytes()).all(|b| b.is_ascii_digit()) {
        return None;
    }
    rest.parse::<f64>().ok().map(|v| sign as f64 * v)
}

/// `+N` or `-N` with any number of digits, e.g. `+50`.
pub fn parse_signed_int(s: &str) -> Option<i64> {
    let (sign, rest) = split_sign(s)?;
    if rest.is_empty() || rest.len() > 18 || !rest.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    rest.parse::<i64>().ok().map(|v| sign * v)
}

fn split_sign(s: &str) -> Option<(i64, &str)> {
    if let Some(r) = s.strip_prefix('+') {
        Some((1, r))
    } else {
        s.strip_prefix('-').map(|r| (-1, r))
    }
}

/// `{:+0w.p}`-style decimal: sign, zero-padded integer part, `frac` decimals.
pub fn format_decimal(v: f64, int: usize, frac: usize) -> String {
    let width = 1 + int + 1 + frac;
    let scale = 10f64.powi(frac as i32);
    let v = (v * scale).round() / scale;
    let v = if v == 0.0 { 0.0 } else { v };
    format!("{v:+0width$.frac$}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strict_shapes() {
        assert_eq!(parse_fixed_int("-0000000114", 10), Some(-114));
        assert_eq!(parse_fixed_int("-000000114", 10), None);
        assert_eq!(parse_fixed_int("0000000114", 10), None);
        assert_eq!(parse_fixed_decimal("+000.0150", Some(3), 4), Some(0.015));
        assert_eq!(parse_fixed_decimal("-076.1849", Some(3), 4), Some(-76.1849));
        assert_eq!(parse_fixed_decimal("+00.0150", Some(3), 4), None);
        assert_eq!(parse_fixed_decimal("+000.015", Some(3), 4), None);
        assert_eq!(parse_fixed_decimal("+1234.5000", None, 4), Some(1234.5));
        assert_eq!(parse_fixed_decimal("+.5000", None, 4), None);
        assert_eq!(parse_fixed_decimal("+0a0.0150", Some(3), 4), None);
        assert_eq!(parse_signed_int("+50"), Some(50));
        assert_eq!(parse_signed_int("50"), None);
        assert_eq!(format_decimal(-76.1849, 3, 4), "-076.1849");
        assert_eq!(format_decimal(0.015, 3, 4), "+000.0150");
        assert_eq!(format_decimal(-0.00001, 3, 4), "+000.0000");
    }
}
