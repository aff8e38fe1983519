//! Numbers for people: fixed significant digits, shortest form.

/// A number at `digits` significant digits, in its shortest form
/// (`7.158096`, `1.5e-7`); used wherever text is meant to be read or diffed.
pub fn format_significant(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    if x == 0.0 {
        return "0".to_string();
    }
    let rounded: f64 = format!("{:.*e}", digits.saturating_sub(1), x).parse().unwrap_or(x);
    let magnitude = rounded.abs().log10();
    if (-5.0..15.0).contains(&magnitude) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}
