//! Probability building blocks that know nothing of friction: the standard
//! normal distribution's CDF and quantile, the Wilson score interval of a
//! proportion, a seeded generator of uniform numbers, and scrambled Halton
//! points.
//!
//! - **Normal CDF**: `Φ(z) = ½ erfc(−z/√2)`, with musl's `erfc` (the `libm`
//!   crate), accurate to a few ulps also in the far tails, where `1 − Φ` would
//!   cancel; the upper tail is computed as `½ erfc(z/√2)` for the same reason.
//! - **Normal quantile**: Wichura's AS 241 (PPND16), three rational
//!   functions accurate to about 1e-16 relative, with one log and one square
//!   root outside the central 85 %.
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
    // Wichura's AS 241 (PPND16): three rational functions, each of degree 7.
    const A: [f64; 8] = [
        3.387_132_872_796_366_6,
        1.331_416_678_917_843_8e2,
        1.971_590_950_306_551_3e3,
        1.373_169_376_550_946e4,
        4.592_195_393_154_987e4,
        6.726_577_092_700_87e4,
        3.343_057_558_358_813e4,
        2.509_080_928_730_122_7e3,
    ];
    const B: [f64; 8] = [
        1.0,
        4.231_333_070_160_091e1,
        6.871_870_074_920_579e2,
        5.394_196_021_424_751e3,
        2.121_379_430_158_659_7e4,
        3.930_789_580_009_271e4,
        2.872_908_573_572_194_3e4,
        5.226_495_278_852_545e3,
    ];
    const C: [f64; 8] = [
        1.423_437_110_749_683_5,
        4.630_337_846_156_545,
        5.769_497_221_460_691,
        3.647_848_324_763_204_5,
        1.270_458_252_452_368_4,
        2.417_807_251_774_506e-1,
        2.272_384_498_926_918_4e-2,
        7.745_450_142_783_414e-4,
    ];
    const D: [f64; 8] = [
        1.0,
        2.053_191_626_637_759,
        1.676_384_830_183_803_8,
        6.897_673_349_851e-1,
        1.481_039_764_274_800_8e-1,
        1.519_866_656_361_645_7e-2,
        5.475_938_084_995_345e-4,
        1.050_750_071_644_416_8e-9,
    ];
    const E: [f64; 8] = [
        6.657_904_643_501_103,
        5.463_784_911_164_114,
        1.784_826_539_917_291_3,
        2.965_605_718_285_049e-1,
        2.653_218_952_657_612_4e-2,
        1.242_660_947_388_078_4e-3,
        2.711_555_568_743_487_6e-5,
        2.010_334_399_292_288_1e-7,
    ];
    const F: [f64; 8] = [
        1.0,
        5.998_322_065_558_879e-1,
        1.369_298_809_227_358e-1,
        1.487_536_129_085_061_5e-2,
        7.868_691_311_456_133e-4,
        1.846_318_317_510_054_8e-5,
        1.421_511_758_316_446e-7,
        2.044_263_103_389_939_7e-15,
    ];
    let ratio = |num: &[f64; 8], den: &[f64; 8], r: f64| {
        let horner = |c: &[f64; 8]| c.iter().rev().fold(0.0, |acc, &k| acc * r + k);
        horner(num) / horner(den)
    };
    let q = p - 0.5;
    if q.abs() <= 0.425 {
        return q * ratio(&A, &B, 0.180_625 - q * q);
    }
    let r = (-(if q < 0.0 { p } else { 1.0 - p }).ln()).sqrt();
    let z = if r <= 5.0 {
        ratio(&C, &D, r - 1.6)
    } else {
        ratio(&E, &F, r - 5.0)
    };
    if q < 0.0 {
        -z
    } else {
        z
    }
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
    /// `⌊2⁶⁴/base⌋ + 1`: `i / base` as a multiply and a shift, exact for `i < 2³²`.
    reciprocal: u64,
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
                HaltonDimension {
                    base,
                    reciprocal: u64::MAX / base + 1,
                    permuted,
                    zeros,
                }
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
                let quotient = if i < 1 << 32 {
                    ((u128::from(i) * u128::from(dimension.reciprocal)) >> 64) as u64
                } else {
                    i / dimension.base
                };
                sum += dimension.permuted[k][(i - quotient * dimension.base) as usize];
                i = quotient;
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
        // The fast division agrees with the plain one across the 2³² switch.
        let h = Halton::new(5, 3);
        let (mut a, mut b) = ([0.0; 5], [0.0; 5]);
        for i in [0, 1, 2, 1000, (1 << 32) - 1, 1 << 32, u64::MAX] {
            h.point(i, &mut a);
            for (d, value) in b.iter_mut().enumerate() {
                let dim = &h.dimensions[d];
                let (mut j, mut sum, mut k) = (i, 0.0, 0);
                while j > 0 && k < dim.permuted.len() {
                    sum += dim.permuted[k][(j % dim.base) as usize];
                    j /= dim.base;
                    k += 1;
                }
                *value = (sum + dim.zeros[k]).clamp(f64::EPSILON / 2.0, 1.0 - f64::EPSILON / 2.0);
            }
            assert_eq!(a, b, "index {i}");
        }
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
