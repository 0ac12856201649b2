//! A minimal complex number (`re + j im`), serialisable as `{ "re": .., "im": .. }`.

use serde::{Deserialize, Serialize};
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A complex number `re + j im`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Complex {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Complex {
    /// `0`.
    pub const ZERO: Complex = Complex { re: 0.0, im: 0.0 };
    /// `1`.
    pub const ONE: Complex = Complex { re: 1.0, im: 0.0 };
    /// `j`.
    pub const J: Complex = Complex { re: 0.0, im: 1.0 };

    /// `re + j im`.
    pub const fn new(re: f64, im: f64) -> Self {
        Complex { re, im }
    }

    /// A real number.
    pub const fn real(re: f64) -> Self {
        Complex { re, im: 0.0 }
    }

    /// `r e^{j phi}`.
    pub fn polar(r: f64, phi: f64) -> Self {
        let (s, c) = phi.sin_cos();
        Complex {
            re: r * c,
            im: r * s,
        }
    }

    /// `e^{j phi}`.
    pub fn cis(phi: f64) -> Self {
        Self::polar(1.0, phi)
    }

    /// Modulus (overflow-safe).
    pub fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }

    /// `|z|^2`.
    pub fn norm_sqr(self) -> f64 {
        self.re * self.re + self.im * self.im
    }

    /// Argument in `(-pi, pi]`.
    pub fn arg(self) -> f64 {
        self.im.atan2(self.re)
    }

    /// Complex conjugate.
    pub fn conj(self) -> Self {
        Complex {
            re: self.re,
            im: -self.im,
        }
    }

    /// `1 / z` (infinite parts for `z = 0`).
    pub fn inv(self) -> Self {
        Complex::ONE / self
    }

    /// `z * s` for a real `s`.
    pub fn scale(self, s: f64) -> Self {
        Complex {
            re: self.re * s,
            im: self.im * s,
        }
    }

    /// Whether both parts are finite.
    pub fn is_finite(self) -> bool {
        self.re.is_finite() && self.im.is_finite()
    }
}

impl From<f64> for Complex {
    fn from(re: f64) -> Self {
        Complex::real(re)
    }
}

impl Add for Complex {
    type Output = Complex;
    fn add(self, o: Complex) -> Complex {
        Complex::new(self.re + o.re, self.im + o.im)
    }
}

impl Add<f64> for Complex {
    type Output = Complex;
    fn add(self, o: f64) -> Complex {
        Complex::new(self.re + o, self.im)
    }
}

impl AddAssign for Complex {
    fn add_assign(&mut self, o: Complex) {
        self.re += o.re;
        self.im += o.im;
    }
}

impl Sub for Complex {
    type Output = Complex;
    fn sub(self, o: Complex) -> Complex {
        Complex::new(self.re - o.re, self.im - o.im)
    }
}

impl SubAssign for Complex {
    fn sub_assign(&mut self, o: Complex) {
        self.re -= o.re;
        self.im -= o.im;
    }
}

impl Neg for Complex {
    type Output = Complex;
    fn neg(self) -> Complex {
        Complex::new(-self.re, -self.im)
    }
}

impl Mul for Complex {
    type Output = Complex;
    fn mul(self, o: Complex) -> Complex {
        Complex::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
}

impl Mul<f64> for Complex {
    type Output = Complex;
    fn mul(self, o: f64) -> Complex {
        self.scale(o)
    }
}

impl Mul<Complex> for f64 {
    type Output = Complex;
    fn mul(self, o: Complex) -> Complex {
        o.scale(self)
    }
}

impl MulAssign for Complex {
    fn mul_assign(&mut self, o: Complex) {
        *self = *self * o;
    }
}

impl Div for Complex {
    type Output = Complex;
    /// Smith's algorithm (no premature overflow).
    fn div(self, o: Complex) -> Complex {
        if o.re.abs() >= o.im.abs() {
            if o.re == 0.0 {
                return Complex::new(self.re / 0.0, self.im / 0.0);
            }
            let r = o.im / o.re;
            let d = o.re + o.im * r;
            Complex::new((self.re + self.im * r) / d, (self.im - self.re * r) / d)
        } else {
            let r = o.re / o.im;
            let d = o.re * r + o.im;
            Complex::new((self.re * r + self.im) / d, (self.im * r - self.re) / d)
        }
    }
}

impl Div<f64> for Complex {
    type Output = Complex;
    fn div(self, o: f64) -> Complex {
        Complex::new(self.re / o, self.im / o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn field_operations() {
        let a = Complex::new(1.0, 2.0);
        let b = Complex::new(-3.0, 0.5);
        let p = a * b;
        assert_eq!(p, Complex::new(-3.0 - 1.0, 0.5 - 6.0));
        let q = p / b;
        assert!((q - a).abs() < 1e-15);
        let q = p / a;
        assert!((q - b).abs() < 1e-15);
        assert!((Complex::cis(0.3).arg() - 0.3).abs() < 1e-15);
        assert!((Complex::new(3.0, 4.0).abs() - 5.0).abs() < 1e-15);
        assert!((Complex::new(0.0, 2.0).inv() - Complex::new(0.0, -0.5)).abs() < 1e-16);
    }
}
