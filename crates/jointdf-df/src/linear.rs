//! Rational transfer functions `G(s) = num(s) / den(s)`.

use crate::complex::Complex;
use serde::{Deserialize, Serialize};

/// `G(s) = (b_0 s^m + ... + b_m) / (a_0 s^n + ... + a_n)`, coefficients in descending
/// powers of `s` (python-control's and MATLAB's `tf(num, den)` order).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TransferFunction {
    /// Numerator coefficients, highest power first.
    pub num: Vec<f64>,
    /// Denominator coefficients, highest power first.
    pub den: Vec<f64>,
}

impl TransferFunction {
    /// `num(s) / den(s)`.
    pub fn new(num: Vec<f64>, den: Vec<f64>) -> Self {
        TransferFunction { num, den }
    }

    /// Checks that the coefficients are finite and the denominator is not zero.
    pub fn validate(&self) -> Result<(), String> {
        if self.num.is_empty() || self.den.is_empty() {
            return Err("transfer function: empty numerator or denominator".into());
        }
        if !self
            .num
            .iter()
            .chain(self.den.iter())
            .all(|c| c.is_finite())
        {
            return Err("transfer function: non-finite coefficient".into());
        }
        if self.den.iter().all(|&c| c == 0.0) {
            return Err("transfer function: zero denominator".into());
        }
        Ok(())
    }

    /// `G(s)`.
    pub fn eval(&self, s: Complex) -> Complex {
        horner(&self.num, s) / horner(&self.den, s)
    }

    /// `G(j w)`.
    pub fn at(&self, w: f64) -> Complex {
        self.eval(Complex::new(0.0, w))
    }
}

/// Polynomial (descending coefficients) at `s`.
pub fn horner(c: &[f64], s: Complex) -> Complex {
    c.iter().fold(Complex::ZERO, |acc, &k| acc * s + k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evaluates_on_the_imaginary_axis() {
        // 8 / (s^3 + 2 s^2 + 2 s + 1) at w = sqrt(2): 8 / (-3).
        let g = TransferFunction::new(vec![8.0], vec![1.0, 2.0, 2.0, 1.0]);
        let v = g.at(2f64.sqrt());
        assert!((v - Complex::real(-8.0 / 3.0)).abs() < 1e-14, "{v:?}");
    }
}
