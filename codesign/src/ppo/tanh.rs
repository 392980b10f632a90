//! The hidden layers' activation, `tanh`, written out: glibc's `tanh` (through `expm1`) took 43 %
//! of a Catch training run's time (`perf`, BENCHMARKS.md "Training throughput"). This one is
//! branch-free arithmetic (the compiler vectorises it over a slice), within a few ulp of the
//! correctly rounded value, and gives the same bits on every machine (no libm in the way).
//!
//! `tanh(x) = -sign(x) e / (2 + e)` with `e = expm1(-2|x|)`; `expm1` on `[-40, 0]` by the usual
//! reduction `y = k ln 2 + r`, `|r| <= ln 2 / 2`, a degree-13 Taylor polynomial for `expm1(r)`
//! (truncation below 1e-17) and `expm1(y) = 2^k expm1(r) + (2^k - 1)`, exact for `k = 0`.

/// `ln 2` split so that `k * LN2_HI` is exact for the `|k| <= 58` used here (fdlibm's split).
const LN2_HI: f64 = 0.693_147_180_369_123_8;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// `1.5 * 2^52`: adding it rounds to an integer, which lands in the mantissa's low bits.
const ROUND: f64 = 6_755_399_441_055_744.0;
/// Below this `tanh` is 1 in f64 (`1 - tanh(20) ~ 8.5e-18`).
const SATURATE: f64 = -40.0;

/// `1 / n!` for n = 2..=13, the Taylor coefficients of `expm1` after the linear term.
const INV_FACT: [f64; 12] = [
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5_040.0,
    1.0 / 40_320.0,
    1.0 / 362_880.0,
    1.0 / 3_628_800.0,
    1.0 / 39_916_800.0,
    1.0 / 479_001_600.0,
    1.0 / 6_227_020_800.0,
];

/// `expm1(y)` for `y` in `[-40, 0]` (NaN gives NaN).
#[inline(always)]
fn expm1_nonpositive(y: f64) -> f64 {
    let t = y * std::f64::consts::LOG2_E + ROUND;
    let k = t - ROUND;
    let r = (y - k * LN2_HI) - k * LN2_LO;
    // r (1 + r/2 (1 + r/3 (...))) as a plain polynomial in Horner form.
    let mut p = INV_FACT[11];
    for c in INV_FACT[..11].iter().rev() {
        p = p * r + c;
    }
    let p = r + r * r * p;
    // t's mantissa holds 2^51 + k; 2^k is built from k's bits (k in [-58, 0]).
    const MANTISSA: u64 = (1 << 52) - 1;
    let k_bits = (t.to_bits() & MANTISSA).wrapping_sub(1 << 51);
    let two_k = f64::from_bits(k_bits.wrapping_add(1023) << 52);
    two_k * p + (two_k - 1.0)
}

/// The hyperbolic tangent (NaN stays NaN, `-0` stays `-0`).
#[inline(always)]
pub fn tanh(x: f64) -> f64 {
    let y = -2.0 * x.abs();
    // Written as a comparison (not `max`) so that NaN passes through.
    let y = if y < SATURATE { SATURATE } else { y };
    let e = expm1_nonpositive(y);
    (-e / (2.0 + e)).copysign(x)
}

/// `tanh` of every entry, in place, vectorised as wide as the processor allows
/// ([`super::wide::widest`]; the same bits as [`tanh`] at every width, tested).
pub fn tanh_in_place(v: &mut [f64]) {
    super::wide::widest(|| tanh_slice(v));
}

#[inline(always)]
fn tanh_slice(v: &mut [f64]) {
    for x in v {
        *x = tanh(*x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place between two finite doubles of the same sign.
    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn agrees_with_the_library_tanh_to_a_few_ulp_everywhere() {
        let mut worst = (0u64, 0.0f64);
        let mut check = |x: f64| {
            let (ours, libm) = (tanh(x), x.tanh());
            let u = ulps(ours, libm);
            if u > worst.0 {
                worst = (u, x);
            }
            assert!(
                u <= 4 || (ours - libm).abs() <= 1e-300,
                "tanh({x:e}): {ours:e} vs {libm:e}, {u} ulp"
            );
        };
        // Log-spaced magnitudes from 1e-300 to 40, both signs, plus a fine linear grid where
        // the reduction changes k and where the result saturates.
        for i in 0..=60_000 {
            let m = 10f64.powf(-300.0 + 301.6 * i as f64 / 60_000.0);
            check(m);
            check(-m);
        }
        for i in 0..=200_000 {
            check(-25.0 + 50.0 * i as f64 / 200_000.0);
        }
        assert!(worst.0 <= 4, "worst {} ulp at {:e}", worst.0, worst.1);
    }

    #[test]
    fn edge_values() {
        assert!(tanh(f64::NAN).is_nan());
        assert_eq!(tanh(f64::INFINITY), 1.0);
        assert_eq!(tanh(f64::NEG_INFINITY), -1.0);
        assert_eq!(tanh(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(tanh(-0.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(tanh(1e3), 1.0);
        assert_eq!(tanh(-1e3), -1.0);
        // Odd: tanh(-x) = -tanh(x) bit for bit.
        for x in [1e-9, 0.1, 0.5, 0.75, 1.0, 3.3, 19.0] {
            assert_eq!(tanh(-x).to_bits(), (-tanh(x)).to_bits());
        }
    }

    #[test]
    fn every_vector_width_gives_the_scalar_bits() {
        // Odd lengths leave remainders for the vector loops; the grid crosses every reduction
        // step and the saturation, with NaN and signed zeros among them.
        let mut x: Vec<f64> = (0..20_001)
            .map(|i| (i as f64 - 10_000.0) * 0.0023)
            .collect();
        x.extend([f64::NAN, 0.0, -0.0, 1e-300, -1e-300, 50.0, -50.0]);
        let want: Vec<u64> = x.iter().map(|x| tanh(*x).to_bits()).collect();
        let bits = |v: Vec<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let mut v = x.clone();
        tanh_in_place(&mut v);
        assert_eq!(bits(v), want, "dispatched");
        let mut v = x.clone();
        tanh_slice(&mut v);
        assert_eq!(bits(v), want, "baseline");
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") {
                let mut v = x.clone();
                // SAFETY: checked just above.
                unsafe { crate::ppo::wide::avx2(|| tanh_slice(&mut v)) };
                assert_eq!(bits(v), want, "AVX2");
            }
            if std::is_x86_feature_detected!("avx512f") {
                let mut v = x.clone();
                // SAFETY: checked just above.
                unsafe { crate::ppo::wide::avx512(|| tanh_slice(&mut v)) };
                assert_eq!(bits(v), want, "AVX-512");
            }
        }
    }
}
