//! Numbers for people: fixed significant digits, shortest form.

/// Powers of ten that are exact in `f64` (10^0 ..= 10^22).
const EXACT_POWERS: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20,
    1e21, 1e22,
];

/// Powers of ten as integers (10^0 ..= 10^19).
const INTEGER_POWERS: [u64; 20] = {
    let mut powers = [1u64; 20];
    let mut i = 1;
    while i < 20 {
        powers[i] = powers[i - 1] * 10;
        i += 1;
    }
    powers
};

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
        Some((mantissa, exponent)) => layout(x < 0.0, mantissa, digits, exponent, out),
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
    let limit = INTEGER_POWERS[digits];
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

/// Two decimal digits of every number below 100.
const DIGIT_PAIRS: &[u8; 200] = b"0001020304050607080910111213141516171819\
2021222324252627282930313233343536373839\
4041424344454647484950515253545556575859\
6061626364656667686970717273747576777879\
8081828384858687888990919293949596979899";

/// `n`'s last `dst.len()` decimal digits, with leading zeros, into `dst`.
fn fixed_digits(mut n: u64, dst: &mut [u8]) {
    let mut end = dst.len();
    while end >= 2 {
        let pair = 2 * (n % 100) as usize;
        n /= 100;
        dst[end - 2..end].copy_from_slice(&DIGIT_PAIRS[pair..pair + 2]);
        end -= 2;
    }
    if end == 1 {
        dst[0] = b'0' + (n % 10) as u8;
    }
}

/// The number of decimal digits of `n` ≥ 1.
fn digit_count(n: u64) -> usize {
    INTEGER_POWERS[1..].iter().take_while(|&&p| n >= p).count() + 1
}

/// Place the decimal point in `mantissa`, whose `count` digits start at the
/// decimal exponent `exponent`, and drop the trailing zeros. The text is
/// written straight into `out`'s spare room (no copy, no allocation once
/// `out` has grown).
fn layout(negative: bool, mantissa: u64, count: usize, exponent: i32, out: &mut Vec<u8>) {
    let start = out.len();
    // A sign, 20 digits, a point, 5 zeros, or an exponent: at most 32 bytes
    // (a constant-size copy, which compiles to a few stores).
    out.extend_from_slice(&[b'0'; 32]);
    let text = &mut out[start..];
    let mut n = usize::from(negative);
    if negative {
        text[0] = b'-';
    }
    let end = if !(-5..15).contains(&exponent) {
        text[n] = b'0' + (mantissa / INTEGER_POWERS[count - 1]) as u8;
        text[n + 1] = b'.';
        fixed_digits(mantissa, &mut text[n + 2..n + 1 + count]);
        n = trim_fraction(text, n + 1 + count);
        text[n] = b'e';
        n += 1;
        if exponent < 0 {
            text[n] = b'-';
            n += 1;
        }
        let width = digit_count(u64::from(exponent.unsigned_abs()));
        fixed_digits(u64::from(exponent.unsigned_abs()), &mut text[n..n + width]);
        n + width
    } else if exponent < 0 {
        // "0.", the zeros after the point (text is zero-filled), the digits.
        text[n + 1] = b'.';
        let first = n + 1 + exponent.unsigned_abs() as usize;
        fixed_digits(mantissa, &mut text[first..first + count]);
        trim_fraction(text, first + count)
    } else {
        let whole = exponent as usize + 1;
        if whole >= count {
            // No fraction: the digits, then zeros up to the point.
            fixed_digits(mantissa, &mut text[n..n + count]);
            n + whole
        } else {
            let split = INTEGER_POWERS[count - whole];
            fixed_digits(mantissa / split, &mut text[n..n + whole]);
            text[n + whole] = b'.';
            fixed_digits(mantissa % split, &mut text[n + whole + 1..n + count + 1]);
            trim_fraction(text, n + count + 1)
        }
    };
    out.truncate(start + end);
}

/// The end of `text[..end]`, a number with a decimal point, once trailing
/// zeros of its fraction (and a bare point) are dropped.
fn trim_fraction(text: &[u8], mut end: usize) -> usize {
    while text[end - 1] == b'0' {
        end -= 1;
    }
    if text[end - 1] == b'.' {
        end -= 1;
    }
    end
}

/// The reference way: Rust's exact decimal rounding, then the shortest form.
fn slow_format(x: f64, digits: usize) -> String {
    let rounded: f64 = format!("{:.*e}", digits.saturating_sub(1), x).parse().unwrap_or(x);
    // Compared directly: log10(999999999999999) rounds to 15.
    if (1e-5..1e15).contains(&rounded.abs()) {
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

    #[test]
    fn every_layout_and_its_boundaries_match_exact_decimal_rounding() {
        // Each branch of the layout (exponent form either side, leading zeros,
        // zeros before the point, a point inside), at and beside its boundaries;
        // no decimal ties (within an ulp of one either rounding is right).
        let cases = [
            1e15,
            999999999999999.0,
            123456789012345.0,
            99999999999999.0,
            1e14,
            1e-5,
            9.9999999999999e-6,
            1.23456789e-6,
            0.00012,
            0.1,
            0.99999999999951,
            1.0,
            10.0,
            12.5,
            100000000000.0,
            123456789012.25,
            1e22,
            1.7976931348623157e308,
            5e-324,
            2.2250738585072014e-308,
            4.503599627370497e15,
            -2.5e-300,
            -0.000012345,
            3.0e-11,
            7.0e-12,
            1e23,
        ];
        for x in cases {
            for digits in [1, 3, 7, 12, 15] {
                assert_eq!(
                    format_significant(x, digits),
                    slow_format(x, digits),
                    "{x:e} at {digits} digits"
                );
            }
        }
        let mut out = b"a,".to_vec();
        push_significant(-7.25, 12, &mut out);
        push_significant(f64::NAN, 12, &mut out);
        assert_eq!(out, b"a,-7.25NaN");
    }
}
