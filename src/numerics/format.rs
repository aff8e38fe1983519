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
    let mut out = Vec::with_capacity(24);
    push_significant(x, digits, &mut out);
    String::from_utf8(out).expect("numbers are ASCII")
}

/// [`format_significant`] appended to `out`, without allocating for the
/// numbers a sweep writes (magnitudes from about `1e-10` to `1e22` at 12 digits).
pub fn push_significant(x: f64, digits: usize, out: &mut Vec<u8>) {
    if !x.is_finite() {
        out.extend_from_slice(if x.is_nan() {
            b"NaN"
        } else if x > 0.0 {
            b"inf"
        } else {
            b"-inf"
        });
        return;
    }
    if x == 0.0 {
        out.push(b'0');
        return;
    }
    match significant_digits(x, digits) {
        Some((mantissa, exponent)) => layout(x < 0.0, mantissa, exponent, out),
        None => out.extend_from_slice(slow_format(x, digits).as_bytes()),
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

/// `floor(log10 a)` for a normal `a > 0`, from its binary exponent `e`:
/// `log10 a` lies in `[e log10 2, (e + 1) log10 2)`, an interval shorter than
/// 1, so the floor is the estimate or one more. The comparison with a power of
/// ten settles it exactly for exponents up to 22 (exact powers); elsewhere it
/// may be one off, which [`significant_digits`] detects.
fn decimal_exponent(a: f64) -> i32 {
    let binary = ((a.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    // ⌊e log10 2⌋ in integers (315653 / 2^20 ≈ log10 2; exact for |e| ≤ 2620).
    let estimate = (binary * 315_653) >> 20;
    let next = estimate + 1;
    let reaches_next = match EXACT_POWERS.get(next.unsigned_abs() as usize) {
        Some(&power) if next >= 0 => a >= power,
        Some(&power) => a * power >= 1.0,
        None => a.log10() >= f64::from(next),
    };
    if reaches_next {
        next
    } else {
        estimate
    }
}

/// The decimal digits of `|x|` rounded to `digits` significant digits, as an
/// integer `n` with `10^(digits−1) ≤ n < 10^digits`, and the decimal
/// exponent of its first digit, by scaling with an exact power of ten (one
/// rounding); `None` where no exact power fits or `x` is subnormal.
fn significant_digits(x: f64, digits: usize) -> Option<(u64, i32)> {
    if !(1..=15).contains(&digits) || !x.is_normal() {
        return None;
    }
    let a = x.abs();
    let limit = EXACT_POWERS[digits] as u64;
    let rounded = |exponent: i32| -> Option<u64> {
        let shift = digits as i32 - 1 - exponent;
        let power = *EXACT_POWERS.get(shift.unsigned_abs() as usize)?;
        let scaled = if shift >= 0 { a * power } else { a / power };
        // Below 2^52 adding ½ is exact, so truncating rounds half away from
        // zero as `round` does, without its library call.
        Some(if scaled < 4_503_599_627_370_496.0 {
            (scaled + 0.5) as u64
        } else {
            scaled.round() as u64
        })
    };
    let mut exponent = decimal_exponent(a);
    let mut n = rounded(exponent)?;
    if n >= limit {
        // The rounding carried into a new digit (9.99… → 10.0…), or the
        // exponent was one low: round again from `a` at the next exponent.
        exponent += 1;
        n = rounded(exponent)?;
    } else if n < limit / 10 {
        // The exponent was one high.
        exponent -= 1;
        n = rounded(exponent)?;
    }
    (limit / 10..limit).contains(&n).then_some((n, exponent))
}

/// Place the decimal point in the digits of `mantissa` (trailing zeros
/// dropped), the first of which has the decimal exponent `exponent`.
fn layout(negative: bool, mut mantissa: u64, exponent: i32, out: &mut Vec<u8>) {
    while mantissa % 10 == 0 {
        mantissa /= 10;
    }
    let mut buffer = itoa::Buffer::new();
    let digits = buffer.format(mantissa).as_bytes();
    if negative {
        out.push(b'-');
    }
    let len = digits.len() as i32;
    if !(-5..15).contains(&exponent) {
        out.push(digits[0]);
        if len > 1 {
            out.push(b'.');
            out.extend_from_slice(&digits[1..]);
        }
        out.push(b'e');
        out.extend_from_slice(itoa::Buffer::new().format(exponent).as_bytes());
    } else if exponent < 0 {
        out.extend_from_slice(b"0.");
        out.extend(std::iter::repeat_n(b'0', (-exponent - 1) as usize));
        out.extend_from_slice(digits);
    } else if exponent + 1 >= len {
        out.extend_from_slice(digits);
        out.extend(std::iter::repeat_n(b'0', (exponent + 1 - len) as usize));
    } else {
        let point = (exponent + 1) as usize;
        out.extend_from_slice(&digits[..point]);
        out.push(b'.');
        out.extend_from_slice(&digits[point..]);
    }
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
