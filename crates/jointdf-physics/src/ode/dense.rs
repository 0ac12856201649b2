//! The continuous extension of one accepted step (Hairer's `CONTD5`, 4th order), on
//! which the events are located.

// Dense output (Hairer's CONTD5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// The continuous extension of one accepted step.
pub(super) struct Dense<const N: usize> {
    r: [[f64; N]; 5],
}

impl<const N: usize> Dense<N> {
    // Inlined into the step's event location (left to itself, the compiler stops inlining
    // it once the integrator has several instantiations).
    #[inline(always)]
    pub(super) fn new(x: &[f64; N], x1: &[f64; N], h: f64, k: &[[f64; N]; 7]) -> Self {
        let mut r = [[0.0; N]; 5];
        for i in 0..N {
            let ydiff = x1[i] - x[i];
            let bspl = h * k[0][i] - ydiff;
            r[0][i] = x[i];
            r[1][i] = ydiff;
            r[2][i] = bspl;
            r[3][i] = ydiff - h * k[6][i] - bspl;
            r[4][i] = h
                * (D1 * k[0][i]
                    + D3 * k[2][i]
                    + D4 * k[3][i]
                    + D5 * k[4][i]
                    + D6 * k[5][i]
                    + D7 * k[6][i]);
        }
        Dense { r }
    }

    #[inline]
    pub(super) fn at(&self, theta: f64) -> [f64; N] {
        let th1 = 1.0 - theta;
        let mut y = [0.0; N];
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = self.r[0][i]
                + theta
                    * (self.r[1][i]
                        + th1 * (self.r[2][i] + theta * (self.r[3][i] + th1 * self.r[4][i])));
        }
        y
    }
}
