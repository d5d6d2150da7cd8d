//! Every ball operation encloses the exact result: a property test on signed balls at
//! several precisions against exact values computed here with num-rational / num-bigint
//! (add, sub, mul, div exactly; √ by squaring the ends; arctan and π by Euler's series
//! atan x = Σ 2²ⁿ(n!)²/(2n+1)! · x²ⁿ⁺¹/(1+x²)ⁿ⁺¹, an independent series with positive terms,
//! summed with every term rounded outwards at 64 bits beyond the ball's precision).

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Signed, Zero};
use proptest::prelude::*;

use super::{Ball, FixedBall, FloatBall};

/// The exact interval [lo, hi] of a ball.
trait Exact: Ball + std::fmt::Debug {
    fn exact_bounds(&self) -> (BigRational, BigRational);
    /// A ball of this kind and precision around the exact value m·2^e (radius `rad` units).
    fn make(&self, m: i64, e: i32, rad: u8) -> Self;
}

fn pow2(e: i64) -> BigRational {
    if e >= 0 {
        BigRational::from_integer(BigInt::one() << e as usize)
    } else {
        BigRational::new(BigInt::one(), BigInt::one() << (-e) as usize)
    }
}

impl Exact for FixedBall {
    fn exact_bounds(&self) -> (BigRational, BigRational) {
        let scale = pow2(-i64::from(self.bits));
        (
            BigRational::from_integer(&self.mid - &self.rad) * &scale,
            BigRational::from_integer(&self.mid + &self.rad) * scale,
        )
    }
    fn make(&self, m: i64, e: i32, rad: u8) -> Self {
        let value = BigRational::from_integer(m.into()) * pow2(i64::from(e));
        let scaled = value * pow2(i64::from(self.bits));
        FixedBall {
            mid: scaled.floor().to_integer(),
            rad: BigInt::from(rad),
            bits: self.bits,
        }
    }
}

impl Exact for FloatBall {
    fn exact_bounds(&self) -> (BigRational, BigRational) {
        let m = BigRational::from_float(self.mid).expect("finite");
        let r = BigRational::from_float(self.rad).expect("finite");
        (&m - &r, m + r)
    }
    fn make(&self, m: i64, e: i32, rad: u8) -> Self {
        let mid = (m as f64) * 2f64.powi(e);
        FloatBall {
            mid,
            rad: f64::from(rad) * mid.abs() * f64::EPSILON,
        }
    }
}

fn inside(x: &BigRational, b: &impl Exact) -> bool {
    let (lo, hi) = b.exact_bounds();
    lo <= *x && *x <= hi
}

/// The points of a ball the laws are checked at: both ends and the midpoint.
fn points(b: &impl Exact) -> [BigRational; 3] {
    let (lo, hi) = b.exact_bounds();
    let mid = (&lo + &hi) / BigRational::from_integer(2.into());
    [lo, mid, hi]
}

/// ⌊a/b⌋ and ⌈a/b⌉ by num-rational (b ≠ 0), not by the ball code's own division.
fn div_floor(a: &BigInt, b: &BigInt) -> BigInt {
    BigRational::new(a.clone(), b.clone()).floor().to_integer()
}

fn div_ceil(a: &BigInt, b: &BigInt) -> BigInt {
    BigRational::new(a.clone(), b.clone()).ceil().to_integer()
}

/// [lo, hi] ∋ atan(p/q) for 0 ≤ p ≤ q, in units of 2^-s (Euler's series, outward rounded).
fn atan_unit_interval(p: &BigInt, q: &BigInt, s: u32) -> (BigInt, BigInt) {
    let p2 = p * p;
    let den = &p2 + q * q;
    let one = BigInt::one() << s as usize;
    let t0 = &one * p * q;
    let (mut lo, mut hi) = (div_floor(&t0, &den), div_ceil(&t0, &den));
    let (mut sum_lo, mut sum_hi) = (BigInt::zero(), BigInt::zero());
    let mut n: u64 = 0;
    while hi > BigInt::one() {
        sum_lo += &lo;
        sum_hi += &hi;
        let num = BigInt::from(2 * n + 2) * &p2;
        let d = BigInt::from(2 * n + 3) * &den;
        lo = div_floor(&(&lo * &num), &d);
        hi = div_ceil(&(&hi * &num), &d);
        n += 1;
    }
    // Tail: Σ_{k ≥ n} t_k ≤ t_n / (1 − y), y = p²/(p² + q²) ≤ 1/2.
    (sum_lo, sum_hi + 2 * hi + 1)
}

/// An enclosure of atan x for rational x, width about 2^-(s-4).
fn atan_reference(x: &BigRational, s: u32) -> (BigRational, BigRational) {
    let scale = pow2(-i64::from(s));
    let (p, q) = (x.numer().abs(), x.denom().clone());
    let (lo, hi) = if p <= q {
        let (a, b) = atan_unit_interval(&p, &q, s);
        (
            BigRational::from_integer(a) * &scale,
            BigRational::from_integer(b) * &scale,
        )
    } else {
        // atan x = π/2 − atan(1/x) for x > 1.
        let (a, b) = atan_unit_interval(&q, &p, s);
        let (pa, pb) = pi_reference(s);
        let half = BigRational::new(1.into(), 2.into());
        (
            &pa * &half - BigRational::from_integer(b) * &scale,
            &pb * &half - BigRational::from_integer(a) * &scale,
        )
    };
    if x.is_negative() {
        (-hi, -lo)
    } else {
        (lo, hi)
    }
}

/// π = 4 atan 1 by Euler's series.
fn pi_reference(s: u32) -> (BigRational, BigRational) {
    let (a, b) = atan_unit_interval(&BigInt::one(), &BigInt::one(), s);
    let four = pow2(2 - i64::from(s));
    (
        BigRational::from_integer(a) * &four,
        BigRational::from_integer(b) * four,
    )
}

fn contains_interval(b: &impl Exact, lo: &BigRational, hi: &BigRational) -> bool {
    let (blo, bhi) = b.exact_bounds();
    blo <= *lo && *hi <= bhi
}

/// An exact binary operation on rationals (`None` where it is undefined).
type ExactOp = fn(&BigRational, &BigRational) -> Option<BigRational>;

/// Checks every operation on x and y; returns a description of the first failure.
fn check<B: Exact>(x: &B, y: &B, reference_bits: u32) -> Result<(), String> {
    let (xs, ys) = (points(x), points(y));
    let ops: [(&str, Option<B>, ExactOp); 4] = [
        ("add", Some(x.add(y)), |a, b| Some(a + b)),
        ("sub", Some(x.sub(y)), |a, b| Some(a - b)),
        ("mul", Some(x.mul(y)), |a, b| Some(a * b)),
        ("div", x.div(y), |a, b| (!b.is_zero()).then(|| a / b)),
    ];
    for (name, result, exact) in ops {
        let Some(result) = result else {
            // Refused (the divisor's ball contains 0): allowed only then.
            let (lo, hi) = y.exact_bounds();
            if lo.is_positive() || hi.is_negative() {
                return Err(format!("{name} refused a divisor that excludes 0"));
            }
            continue;
        };
        for a in &xs {
            for b in &ys {
                if let Some(v) = exact(a, b) {
                    if !inside(&v, &result) {
                        return Err(format!("{name}({a}, {b}) = {v} outside {result:?}"));
                    }
                }
            }
        }
    }
    if let Some(root) = x.sqrt() {
        let (lo, hi) = root.exact_bounds();
        for a in &xs {
            let low_ok = !lo.is_positive() || &lo * &lo <= *a;
            if !(low_ok && !hi.is_negative() && &hi * &hi >= *a) {
                return Err(format!("sqrt({a}) outside {root:?}"));
            }
        }
    }
    if let Some(arctan) = x.atan() {
        for a in &xs {
            let (lo, hi) = atan_reference(a, reference_bits);
            if !contains_interval(&arctan, &lo, &hi) {
                return Err(format!("atan({a}) in [{lo}, {hi}] outside {arctan:?}"));
            }
        }
    }
    let (lo, hi) = pi_reference(reference_bits);
    if !contains_interval(&x.pi(), &lo, &hi) {
        return Err("pi outside its ball".to_string());
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn fixed_balls_enclose_every_exact_result(
        bits in prop::sample::select(vec![16u32, 64, 128, 256]),
        xm in -(1i64 << 40)..(1i64 << 40), xe in -44i32..4, xr in 0u8..6,
        ym in -(1i64 << 40)..(1i64 << 40), ye in -44i32..4, yr in 0u8..6,
    ) {
        let base = FixedBall { mid: BigInt::zero(), rad: BigInt::zero(), bits };
        let x = base.make(xm, xe, xr);
        let y = base.make(ym, ye, yr);
        prop_assert_eq!(check(&x, &y, bits + 64), Ok(()));
    }

    #[test]
    fn float_balls_enclose_every_exact_result(
        xm in -(1i64 << 52)..(1i64 << 52), xe in -80i32..30, xr in 0u8..6,
        ym in -(1i64 << 52)..(1i64 << 52), ye in -80i32..30, yr in 0u8..6,
    ) {
        let base = FloatBall::exact(0.0);
        let x = base.make(xm, xe, xr);
        let y = base.make(ym, ye, yr);
        prop_assert_eq!(check(&x, &y, 53 + 64), Ok(()));
    }
}
