//! The number type the model computes with: `f64`, or a dual number
//! ([`num_dual::Dual64`]) that carries a directional derivative along with
//! each value (see [`super::directional_derivatives`]).
//!
//! The model's functions are generic over [`Scalar`]. For `f64` every
//! operation is the one the model would write without the generics, so its
//! results are the same bit for bit; for `Dual64` the real parts are those
//! same `f64` results, and the derivative parts follow by the chain rule.
//! Most operations come from [`DualNum`], whose `Dual64` forms of `+`, `-`,
//! `*`, `/` by an `f64`, `abs`, `sin`, `cos`, `sin_cos`, `atan`, `exp`,
//! `sqrt` and `recip` compute their real parts as `f64` does. This trait adds the few that
//! num-dual rounds differently (division, `tan`, `mul_add`), and the two
//! non-smooth functions the model needs (`max`, `clamp`), which decide on the
//! real part.
//!
//! Constants and parameters multiply from the right (`v * p.c_w`), since
//! `f64 * T` is not defined for a generic `T`; floating-point addition and
//! multiplication are commutative, so each formula rounds as it did on `f64`.

use num_dual::{Dual64, DualNum};

/// A real number of the model: `f64`, or `Dual64` for derivatives.
///
/// Where the model branches on a value it compares the real part,
/// [`re`](num_dual::DualStruct::re), and the derivative is that of the
/// branch taken.
pub trait Scalar: DualNum<Primitive = f64> + Copy {
    /// `self / divisor`, with the real part rounded as `f64` division rounds
    /// it (num-dual's `Dual64` division multiplies by the reciprocal).
    fn divided_by(self, divisor: Self) -> Self;

    /// `tan(self)`, with the real part `f64::tan` (num-dual's `Dual64`
    /// divides the sine by the cosine).
    fn tangent(self) -> Self;

    /// `self * a + b` with one rounding, as `f64::mul_add` (num-dual's
    /// `Dual64` rounds twice).
    fn fused_mul_add(self, a: Self, b: Self) -> Self;

    /// `max(self, floor)` as `f64::max`; the derivative is 0 where `floor`
    /// is taken.
    fn at_least(self, floor: f64) -> Self;

    /// `clamp(self, min, max)` as `f64::clamp`; the derivative is 0 where a
    /// bound is taken.
    fn clamped(self, min: f64, max: f64) -> Self;
}

impl Scalar for f64 {
    #[inline]
    fn divided_by(self, divisor: Self) -> Self {
        self / divisor
    }

    #[inline]
    fn tangent(self) -> Self {
        self.tan()
    }

    #[inline]
    fn fused_mul_add(self, a: Self, b: Self) -> Self {
        self.mul_add(a, b)
    }

    #[inline]
    fn at_least(self, floor: f64) -> Self {
        self.max(floor)
    }

    #[inline]
    fn clamped(self, min: f64, max: f64) -> Self {
        self.clamp(min, max)
    }
}

impl Scalar for Dual64 {
    #[inline]
    fn divided_by(self, divisor: Self) -> Self {
        // (a/b)' = (a' - (a/b)*b') / b
        let quotient = self.re / divisor.re;
        Dual64::new(quotient, (self.eps - quotient * divisor.eps) / divisor.re)
    }

    #[inline]
    fn tangent(self) -> Self {
        // tan' = 1 + tan^2
        let tan = self.re.tan();
        Dual64::new(tan, self.eps * tan.mul_add(tan, 1.0))
    }

    #[inline]
    fn fused_mul_add(self, a: Self, b: Self) -> Self {
        Dual64::new(
            self.re.mul_add(a.re, b.re),
            self.eps * a.re + self.re * a.eps + b.eps,
        )
    }

    #[inline]
    fn at_least(self, floor: f64) -> Self {
        let eps = if self.re > floor { self.eps } else { 0.0 };
        Dual64::new(self.re.max(floor), eps)
    }

    #[inline]
    fn clamped(self, min: f64, max: f64) -> Self {
        let eps = if self.re < min || self.re > max {
            0.0
        } else {
            self.eps
        };
        Dual64::new(self.re.clamp(min, max), eps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Real parts that exercise rounding: no exact quotients or tangents.
    const VALUES: [f64; 6] = [0.1, -0.7, 1.3, 3.0, -25.0, 1e-3];

    fn dual(re: f64) -> Dual64 {
        Dual64::new(re, 1.0)
    }

    #[test]
    fn real_parts_are_the_f64_results_bit_for_bit() {
        for a in VALUES {
            for b in VALUES {
                let quotient = dual(a).divided_by(dual(b)).re;
                assert_eq!(quotient.to_bits(), (a / b).to_bits(), "{a} / {b}");
                let fused = dual(a).fused_mul_add(dual(b), dual(0.3)).re;
                assert_eq!(fused.to_bits(), a.mul_add(b, 0.3).to_bits(), "{a}*{b}+0.3");
            }
            assert_eq!(dual(a).tangent().re.to_bits(), a.tan().to_bits());
            assert_eq!(dual(a).at_least(0.5).re.to_bits(), a.max(0.5).to_bits());
            assert_eq!(
                dual(a).clamped(-1.0, 1.0).re.to_bits(),
                a.clamp(-1.0, 1.0).to_bits()
            );
        }
    }

    #[test]
    fn derivative_parts_follow_the_calculus() {
        let tolerance = 1e-14;
        for a in VALUES {
            for b in VALUES {
                // d(a/b) along (1, 1) = (b - a)/b^2
                let quotient = dual(a).divided_by(dual(b)).eps;
                let expected = (b - a) / (b * b);
                assert!((quotient - expected).abs() <= tolerance * expected.abs().max(1.0));
            }
            let tangent = dual(a).tangent().eps;
            let expected = 1.0 / (a.cos() * a.cos());
            assert!((tangent - expected).abs() <= tolerance * expected.abs().max(1.0));
            assert_eq!(dual(a).at_least(0.5).eps, if a > 0.5 { 1.0 } else { 0.0 });
        }
        // d(a*b + c) along (1, 1, 1) = b + a + 1
        assert_eq!(dual(2.0).fused_mul_add(dual(5.0), dual(1.0)).eps, 8.0);
        assert_eq!(dual(0.5).clamped(0.0, 1.0).eps, 1.0);
        assert_eq!(dual(1.5).clamped(0.0, 1.0).eps, 0.0);
    }
}
