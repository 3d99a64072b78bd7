//! The number type the model computes with: `f64`, or a dual number
//! ([`num_dual::Dual64`]) that carries a directional derivative along with
//! each value (see [`super::directional_derivatives`]).
//!
//! The model's functions are generic over [`Scalar`]. For `f64` every
//! operation is the one the model would write without the generics, so its
//! results are the same bit for bit; for `Dual64` the real parts are those
//! same `f64` results, and the derivative parts follow by the chain rule.
//! The arithmetic comes from [`DualNum`], whose `Dual64` forms of `+`, `-`,
//! `*`, `/` by an `f64`, `abs`, `sqrt` and `recip` compute their real parts
//! as `f64` does. This trait adds division, which num-dual rounds
//! differently, the two non-smooth functions the model needs (`max`,
//! `clamp`), which decide on the real part, and every transcendental
//! function.
//!
//! The transcendental functions, and `mul_add`, come from the [`libm`]
//! crate, a port of musl's C library to Rust, and not from the platform's C
//! library, which `f64::sin` and num-dual's `DualNum::sin` call: glibc,
//! Microsoft's runtime and Apple's libm are different implementations, which
//! round some results differently in the last bit. With one implementation, compiled into the FMU, the model gives the same bits,
//! values and derivatives, on every platform, so a study reruns identically
//! anywhere. The basic operations and `sqrt` are correctly rounded by IEEE
//! 754 everywhere; their results need no such care.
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

    /// `sin(self)`, as `libm::sin`.
    fn sine(self) -> Self;

    /// `cos(self)`, as `libm::cos`.
    fn cosine(self) -> Self;

    /// `(sin(self), cos(self))`, as `libm::sincos`, which shares the
    /// argument reduction and rounds each as [`Scalar::sine`] and
    /// [`Scalar::cosine`] do.
    fn sine_cosine(self) -> (Self, Self);

    /// `tan(self)`, as `libm::tan`.
    fn tangent(self) -> Self;

    /// `arctan(self)`, as `libm::atan`.
    fn arctangent(self) -> Self;

    /// `exp(self)`, as `libm::exp`.
    fn exponential(self) -> Self;

    /// `self * a + b` with one rounding, as `libm::fma` (num-dual's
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
    fn sine(self) -> Self {
        libm::sin(self)
    }

    #[inline]
    fn cosine(self) -> Self {
        libm::cos(self)
    }

    #[inline]
    fn sine_cosine(self) -> (Self, Self) {
        libm::sincos(self)
    }

    #[inline]
    fn tangent(self) -> Self {
        libm::tan(self)
    }

    #[inline]
    fn arctangent(self) -> Self {
        libm::atan(self)
    }

    #[inline]
    fn exponential(self) -> Self {
        libm::exp(self)
    }

    #[inline]
    fn fused_mul_add(self, a: Self, b: Self) -> Self {
        libm::fma(self, a, b)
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
    fn sine(self) -> Self {
        // sin' = cos
        let (sin, cos) = libm::sincos(self.re);
        Dual64::new(sin, self.eps * cos)
    }

    #[inline]
    fn cosine(self) -> Self {
        // cos' = -sin
        let (sin, cos) = libm::sincos(self.re);
        Dual64::new(cos, -self.eps * sin)
    }

    #[inline]
    fn sine_cosine(self) -> (Self, Self) {
        let (sin, cos) = libm::sincos(self.re);
        (
            Dual64::new(sin, self.eps * cos),
            Dual64::new(cos, -self.eps * sin),
        )
    }

    #[inline]
    fn tangent(self) -> Self {
        // tan' = 1 + tan^2
        let tan = libm::tan(self.re);
        Dual64::new(tan, self.eps * libm::fma(tan, tan, 1.0))
    }

    #[inline]
    fn arctangent(self) -> Self {
        // arctan' = 1 / (1 + x^2)
        let x = self.re;
        Dual64::new(libm::atan(x), self.eps / libm::fma(x, x, 1.0))
    }

    #[inline]
    fn exponential(self) -> Self {
        // exp' = exp
        let exp = libm::exp(self.re);
        Dual64::new(exp, self.eps * exp)
    }

    #[inline]
    fn fused_mul_add(self, a: Self, b: Self) -> Self {
        Dual64::new(
            libm::fma(self.re, a.re, b.re),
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

    fn assert_close(got: f64, expected: f64, what: &str) {
        let tolerance = 1e-14;
        assert!(
            (got - expected).abs() <= tolerance * expected.abs().max(1.0),
            "{what}: {got} vs {expected}"
        );
    }

    #[test]
    fn real_parts_are_the_f64_results_bit_for_bit() {
        for a in VALUES {
            for b in VALUES {
                let quotient = dual(a).divided_by(dual(b)).re;
                assert_eq!(quotient.to_bits(), (a / b).to_bits(), "{a} / {b}");
                let fused = dual(a).fused_mul_add(dual(b), dual(0.3)).re;
                let expected = a.fused_mul_add(b, 0.3);
                assert_eq!(fused.to_bits(), expected.to_bits(), "{a}*{b}+0.3");
            }
            let (sin, cos) = dual(a).sine_cosine();
            for (got, expected, what) in [
                (dual(a).sine().re, libm::sin(a), "sin"),
                (dual(a).cosine().re, libm::cos(a), "cos"),
                (sin.re, libm::sin(a), "sin of sin_cos"),
                (cos.re, libm::cos(a), "cos of sin_cos"),
                (dual(a).tangent().re, libm::tan(a), "tan"),
                (dual(a).arctangent().re, libm::atan(a), "atan"),
                (dual(a).exponential().re, libm::exp(a), "exp"),
                (dual(a).at_least(0.5).re, a.max(0.5), "max"),
                (dual(a).clamped(-1.0, 1.0).re, a.clamp(-1.0, 1.0), "clamp"),
            ] {
                assert_eq!(got.to_bits(), expected.to_bits(), "{what}({a})");
            }
        }
    }

    #[test]
    fn the_f64_functions_are_libm_s() {
        // The model takes sin and cos of one angle from either form.
        for i in -10_000..=10_000 {
            let a = f64::from(i) * 1.7e-3;
            let (sin, cos) = a.sine_cosine();
            assert_eq!(sin.to_bits(), a.sine().to_bits(), "sin({a})");
            assert_eq!(cos.to_bits(), a.cosine().to_bits(), "cos({a})");
        }
        for a in VALUES {
            assert_eq!(a.sine().to_bits(), libm::sin(a).to_bits());
            assert_eq!(a.cosine().to_bits(), libm::cos(a).to_bits());
            assert_eq!(a.tangent().to_bits(), libm::tan(a).to_bits());
            assert_eq!(a.arctangent().to_bits(), libm::atan(a).to_bits());
            assert_eq!(a.exponential().to_bits(), libm::exp(a).to_bits());
        }
        // One rounding: 0.1*10 - 1 is 2^-54 exactly, which two roundings lose.
        assert_eq!(0.1.fused_mul_add(10.0, -1.0), f64::EPSILON / 4.0);
    }

    #[test]
    fn derivative_parts_follow_the_calculus() {
        for a in VALUES {
            for b in VALUES {
                // d(a/b) along (1, 1) = (b - a)/b^2
                let quotient = dual(a).divided_by(dual(b)).eps;
                assert_close(quotient, (b - a) / (b * b), "quotient");
            }
            let (sin, cos) = (libm::sin(a), libm::cos(a));
            let (dual_sin, dual_cos) = dual(a).sine_cosine();
            assert_close(dual(a).sine().eps, cos, "sin'");
            assert_close(dual_sin.eps, cos, "sin' of sin_cos");
            assert_close(dual(a).cosine().eps, -sin, "cos'");
            assert_close(dual_cos.eps, -sin, "cos' of sin_cos");
            assert_close(dual(a).tangent().eps, 1.0 / (cos * cos), "tan'");
            assert_close(dual(a).arctangent().eps, 1.0 / (1.0 + a * a), "atan'");
            assert_close(dual(a).exponential().eps, libm::exp(a), "exp'");
            assert_eq!(dual(a).at_least(0.5).eps, if a > 0.5 { 1.0 } else { 0.0 });
        }
        // d(a*b + c) along (1, 1, 1) = b + a + 1
        assert_eq!(dual(2.0).fused_mul_add(dual(5.0), dual(1.0)).eps, 8.0);
        assert_eq!(dual(0.5).clamped(0.0, 1.0).eps, 1.0);
        assert_eq!(dual(1.5).clamped(0.0, 1.0).eps, 0.0);
    }
}
