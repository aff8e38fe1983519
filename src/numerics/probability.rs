//! Probability building blocks that know nothing of friction: the standard
//! normal distribution's CDF and quantile, the Wilson score interval of a
//! proportion, a seeded generator of uniform numbers, and scrambled Halton
//! points.
//!
//! - **Normal CDF**: `Φ(z) = ½ erfc(−z/√2)`, with musl's `erfc` (the `libm`
//!   crate), accurate to a few ulps also in the far tails, where `1 − Φ` would
//!   cancel; the upper tail is computed as `½ erfc(z/√2)` for the same reason.
//! - **Normal quantile**: Acklam's rational approximation (relative error
//!   1.15e-9), polished by one Halley step on `Φ(z) − p`, which leaves it at
//!   the CDF's own accuracy.
//! - **Wilson interval**: for `k` successes of `n` independent trials,
//!   `(p̂ + z²/2n ± z √(p̂(1−p̂)/n + z²/4n²)) / (1 + z²/n)`; unlike the normal
//!   approximation it is never empty or outside `[0, 1]`, and at `k = 0` its
//!   upper end is `z²/(n + z²)`, the "rule of three" of a rare event.
//! - **Generator**: xoshiro256** seeded through splitmix64 (Blackman and
//!   Vigna), a uniform number `(⌊x/2¹¹⌋ + ½)·2⁻⁵³` strictly inside `(0, 1)`.
//! - **Scrambled Halton points**: the radical inverse of the index in the
//!   `j`-th prime base, each digit passed through a random permutation of
//!   its own (per dimension and digit position, drawn from the seed; the
//!   digits beyond the index's own are permuted zeros), carried to 53 bits.
//!   The scramble removes the correlation between high dimensions of the
//!   plain sequence and makes the points a random sample in distribution.

/// The standard normal quantile of 0.975: a 95 % two-sided interval is `±Z95` standard errors.
pub const Z95: f64 = 1.959_963_984_540_054;

/// `Φ(z)`, the standard normal CDF.
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
}

/// `1 − Φ(z)`, computed without cancellation.
pub fn normal_sf(z: f64) -> f64 {
    0.5 * libm::erfc(z / std::f64::consts::SQRT_2)
}

/// `Φ⁻¹(p)` for `p` in `(0, 1)`; `∓∞` at 0 and 1, NaN outside.
pub fn normal_quantile(p: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    let low = 0.02425;
    let z = if p < low {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - low {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    // One Halley step on Φ(z) − p, the error taken on the side that does not cancel.
    let e = if p < 0.5 {
        normal_cdf(z) - p
    } else {
        (1.0 - p) - normal_sf(z)
    };
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (0.5 * z * z).exp();
    z - u / (1.0 + 0.5 * z * u)
}

/// The Wilson score interval `(lo, hi)` of a proportion: `k` of `n`
/// independent trials, `z` standard errors each side ([`Z95`] for 95 %).
pub fn wilson_interval(k: u64, n: u64, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = z * z;
    let centre = p + z2 / (2.0 * n);
    let spread = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    let scale = 1.0 + z2 / n;
    // The ends at none or all, exactly (the formula rounds them a hair inside).
    (
        if k == 0.0 {
            0.0
        } else {
            ((centre - spread) / scale).max(0.0)
        },
        if k == n {
            1.0
        } else {
            ((centre + spread) / scale).min(1.0)
        },
    )
}

/// A seeded generator of uniform numbers (xoshiro256**).
#[derive(Debug, Clone)]
pub struct Generator {
    state: [u64; 4],
}

/// splitmix64: the seeding sequence xoshiro's authors recommend.
fn splitmix(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Generator {
    /// The generator of `seed` and `stream`: distinct streams are independent
    /// sequences, so that a chunk of draws is the same whichever thread runs it.
    pub fn new(seed: u64, stream: u64) -> Generator {
        let mut mixed = stream;
        let mut x = seed ^ splitmix(&mut mixed);
        let state = [splitmix(&mut x), splitmix(&mut x), splitmix(&mut x), splitmix(&mut x)];
        Generator { state }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.state;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// A uniform number strictly inside `(0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform whole number in `0..n` (`n ≥ 1`), by Lemire's multiply-shift (bias below 2⁻⁶⁴·n).
    pub fn below(&mut self, n: u64) -> u64 {
        ((u128::from(self.next_u64()) * u128::from(n)) >> 64) as u64
    }
}

/// The first primes: the bases of the Halton dimensions.
const PRIMES: [u64; 32] = [
    2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53, 59, 61, 67, 71, 73, 79, 83, 89, 97, 101, 103, 107, 109,
    113, 127, 131,
];

/// Most dimensions of [`Halton`] points.
pub const MAX_HALTON_DIMENSIONS: usize = PRIMES.len();

/// One dimension of scrambled Halton points: its base, a permutation of the
/// digits per digit position, and the value of the permuted zeros from each
/// position on (the digits an index does not have).
#[derive(Debug, Clone)]
struct HaltonDimension {
    base: u64,
    /// `permuted[k][d]`: digit `d` at position `k`, permuted, times `base^−(k+1)`.
    permuted: Vec<Vec<f64>>,
    /// `zeros[k]`: the permuted zeros at positions `k, k+1, …`, weighted likewise.
    zeros: Vec<f64>,
}

/// Scrambled Halton points in `dimensions ≤ MAX_HALTON_DIMENSIONS` dimensions.
#[derive(Debug, Clone)]
pub struct Halton {
    dimensions: Vec<HaltonDimension>,
}

impl Halton {
    /// The points of `dimensions` dimensions scrambled by `seed`.
    pub fn new(dimensions: usize, seed: u64) -> Halton {
        assert!(
            dimensions <= MAX_HALTON_DIMENSIONS,
            "at most {MAX_HALTON_DIMENSIONS} Halton dimensions"
        );
        let mut generator = Generator::new(seed, 0x4a17_0a00);
        let dimensions = PRIMES[..dimensions]
            .iter()
            .map(|&base| {
                // Enough positions that the last weighs less than 2⁻⁵³.
                let positions = (53.0 / (base as f64).log2()).ceil() as usize + 1;
                let mut weight = 1.0 / base as f64;
                let mut permuted = Vec::with_capacity(positions);
                for _ in 0..positions {
                    let mut digits: Vec<u64> = (0..base).collect();
                    for i in (1..digits.len()).rev() {
                        let j = generator.below(i as u64 + 1) as usize;
                        digits.swap(i, j);
                    }
                    permuted.push(digits.iter().map(|&d| d as f64 * weight).collect::<Vec<f64>>());
                    weight /= base as f64;
                }
                let mut zeros = vec![0.0; positions + 1];
                for k in (0..positions).rev() {
                    zeros[k] = zeros[k + 1] + permuted[k][0];
                }
                HaltonDimension { base, permuted, zeros }
            })
            .collect();
        Halton { dimensions }
    }

    /// The point of `index` (any `u64`), each coordinate strictly inside `(0, 1)`, into `out`.
    pub fn point(&self, index: u64, out: &mut [f64]) {
        for (dimension, x) in self.dimensions.iter().zip(out.iter_mut()) {
            let mut i = index;
            let mut sum = 0.0;
            let mut k = 0;
            while i > 0 && k < dimension.permuted.len() {
                sum += dimension.permuted[k][(i % dimension.base) as usize];
                i /= dimension.base;
                k += 1;
            }
            sum += dimension.zeros[k];
            // The sum of rounded terms may touch an end; the points stay inside.
            *x = sum.clamp(f64::EPSILON / 2.0, 1.0 - f64::EPSILON / 2.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_inverts_the_cdf() {
        for &p in &[1e-300, 1e-12, 1e-6, 0.01, 0.02425, 0.3, 0.5, 0.7, 0.99, 1.0 - 1e-9] {
            let z = normal_quantile(p);
            let back = if p < 0.5 { normal_cdf(z) } else { 1.0 - normal_sf(z) };
            assert!(
                (back - p).abs() <= 1e-14 * p.max(1e-300) + 1e-16,
                "p = {p}: Φ(Φ⁻¹(p)) = {back}"
            );
        }
        assert_eq!(normal_quantile(0.5), 0.0);
        assert!((normal_quantile(0.975) - Z95).abs() < 1e-15);
    }

    #[test]
    fn wilson_interval_of_no_successes_is_the_rule_of_three() {
        let (lo, hi) = wilson_interval(0, 1000, Z95);
        assert_eq!(lo, 0.0);
        assert!((hi - Z95 * Z95 / (1000.0 + Z95 * Z95)).abs() < 1e-15);
        let (lo, hi) = wilson_interval(500, 1000, Z95);
        assert!(lo < 0.5 && hi > 0.5 && (0.5 - lo - (hi - 0.5)).abs() < 1e-12);
    }

    #[test]
    fn halton_points_are_uniform_in_each_dimension() {
        let halton = Halton::new(5, 7);
        let n = 1 << 14;
        let mut x = [0.0; 5];
        let mut sums = [0.0; 5];
        let mut below_tenth = [0u32; 5];
        for i in 0..n {
            halton.point(i, &mut x);
            for d in 0..5 {
                assert!(x[d] > 0.0 && x[d] < 1.0);
                sums[d] += x[d];
                below_tenth[d] += u32::from(x[d] < 0.1);
            }
        }
        for d in 0..5 {
            assert!(
                (sums[d] / n as f64 - 0.5).abs() < 1e-3,
                "dimension {d}: mean {}",
                sums[d] / n as f64
            );
            assert!((f64::from(below_tenth[d]) / n as f64 - 0.1).abs() < 2e-3);
        }
        // Another seed scrambles differently.
        let (mut a, mut b) = ([0.0; 5], [0.0; 5]);
        Halton::new(5, 8).point(3, &mut b);
        halton.point(3, &mut a);
        assert_ne!(a, b);
    }

    #[test]
    fn generator_streams_differ_and_repeat() {
        let (mut a, mut b, mut c) = (Generator::new(1, 0), Generator::new(1, 1), Generator::new(1, 0));
        let (x, y, z) = (a.uniform(), b.uniform(), c.uniform());
        assert_ne!(x, y);
        assert_eq!(x, z);
        assert!(x > 0.0 && x < 1.0);
    }
}
