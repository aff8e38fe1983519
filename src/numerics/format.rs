//! Numbers for people: fixed significant digits, shortest form.

/// Powers of ten that are exact in `f64` (10^0 ..= 10^22).
const EXACT_POWERS: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20,
    1e21, 1e22,
];

/// A number at `digits` significant digits, in its shortest form
/// (`7.158096`, `1.5e-7`); used wherever text is meant to be read or diffed.
/// Plain notation for magnitudes in `[1e-5, 1e15)`, exponent notation outside.
pub fn format_significant(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    if x == 0.0 {
        return "0".to_string();
    }
    match significant_digits(x, digits) {
        Some((mantissa, exponent)) => layout(x < 0.0, &mantissa, exponent),
        None => slow_format(x, digits),
    }
}

/// A number as written back to the user in a message: the shortest digits
/// that read back to the same `f64`, in exponent notation outside `[1e-5, 1e15)`
/// (`-1e300`, not 301 digits).
pub fn format_shortest(x: f64) -> String {
    if !x.is_finite() || x == 0.0 || (1e-5..1e15).contains(&x.abs()) {
        x.to_string()
    } else {
        format!("{x:e}")
    }
}

/// The decimal digits (trailing zeros removed) and the decimal exponent of
/// `|x|` rounded to `digits` significant digits, by scaling with an exact
/// power of ten (one rounding); `None` where no exact power fits.
fn significant_digits(x: f64, digits: usize) -> Option<(String, i32)> {
    if !(1..=15).contains(&digits) {
        return None;
    }
    let a = x.abs();
    let mut exponent = a.log10().floor() as i32;
    let shift = digits as i32 - 1 - exponent;
    let power = *EXACT_POWERS.get(shift.unsigned_abs() as usize)?;
    let scaled = if shift >= 0 { a * power } else { a / power };
    let mut n = scaled.round() as u64;
    let limit = EXACT_POWERS[digits] as u64;
    if n >= limit {
        // Rounding carried into a new digit (9.99… → 10.0…), or log10 was one low.
        n = (n + 5) / 10;
        exponent += 1;
    } else if n < limit / 10 {
        // log10 was one high.
        return None;
    }
    let mut text = n.to_string();
    while text.len() > 1 && text.ends_with('0') {
        text.pop();
    }
    Some((text, exponent))
}

/// Place the decimal point: `digits` × 10^(exponent − len + 1).
fn layout(negative: bool, digits: &str, exponent: i32) -> String {
    let mut out = String::with_capacity(digits.len() + 8);
    if negative {
        out.push('-');
    }
    let len = digits.len() as i32;
    if !(-5..15).contains(&exponent) {
        out.push_str(&digits[..1]);
        if len > 1 {
            out.push('.');
            out.push_str(&digits[1..]);
        }
        out.push('e');
        out.push_str(&exponent.to_string());
    } else if exponent < 0 {
        out.push_str("0.");
        out.extend(std::iter::repeat_n('0', (-exponent - 1) as usize));
        out.push_str(digits);
    } else if exponent + 1 >= len {
        out.push_str(digits);
        out.extend(std::iter::repeat_n('0', (exponent + 1 - len) as usize));
    } else {
        let point = (exponent + 1) as usize;
        out.push_str(&digits[..point]);
        out.push('.');
        out.push_str(&digits[point..]);
    }
    out
}

/// The reference way: Rust's exact decimal rounding, then the shortest form.
fn slow_format(x: f64, digits: usize) -> String {
    let rounded: f64 = format!("{:.*e}", digits.saturating_sub(1), x).parse().unwrap_or(x);
    let magnitude = rounded.abs().log10();
    if (-5.0..15.0).contains(&magnitude) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_path_matches_exact_decimal_rounding() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut mismatches = 0;
        for i in 0..200_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let mantissa = (state >> 11) as f64 / (1u64 << 53) as f64;
            let x = (mantissa + 0.5) * 10f64.powi((i % 50) - 25) * if i % 3 == 0 { -1.0 } else { 1.0 };
            let (fast, slow) = (format_significant(x, 12), slow_format(x, 12));
            if fast != slow {
                // Only a decimal tie at the 13th digit (…5 exactly, within an
                // ulp) may round the other way.
                let thirteen = format!("{x:.12e}");
                assert!(
                    thirteen.split('e').next().unwrap().ends_with('5'),
                    "{x:e}: fast {fast}, exact {slow}"
                );
                mismatches += 1;
            }
        }
        assert!(mismatches < 20, "{mismatches} ties rounded differently");
    }

    #[test]
    fn shapes() {
        assert_eq!(format_significant(7.158095887705394, 7), "7.158096");
        assert_eq!(format_significant(1.5e-7, 12), "1.5e-7");
        assert_eq!(format_significant(-0.000012345, 3), "-0.0000123");
        assert_eq!(format_significant(123456.0, 3), "123000");
        assert_eq!(format_significant(9.9999999999999, 12), "10");
        assert_eq!(format_significant(2.5e20, 12), "2.5e20");
        assert_eq!(format_significant(0.0, 12), "0");
        assert_eq!(format_significant(1e-300, 12), "1e-300");
    }
}
