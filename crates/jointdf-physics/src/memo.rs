//! A memo of the last call of a pure function, shared by the integrator (its
//! step-size controller) and the arm (its mass matrix).

/// The result of a pure function `f64 -> T` for the last argument it was asked for
/// (compared by bits): when the same argument comes back, the result is returned without
/// calling the function again, with the same bits. A cache, not state: it compares equal
/// to any other and is not serialized. Used for `err_old.powf(BETA)` in the integrator
/// (short communication steps keep the error at its floor `1e-4` step after step) and
/// for `sin_cos(q2)` of the arm's mass matrix.
#[derive(Clone, Debug, Default)]
pub(crate) struct LastCall<T: Copy>(std::cell::Cell<Option<(u64, T)>>);

impl<T: Copy> LastCall<T> {
    /// `f(x)`, or the stored result when `x` has the bits of the last argument.
    #[inline]
    pub(crate) fn get(&self, x: f64, f: impl FnOnce(f64) -> T) -> T {
        if let Some((bits, y)) = self.0.get()
            && bits == x.to_bits()
        {
            return y;
        }
        let y = f(x);
        self.0.set(Some((x.to_bits(), y)));
        y
    }
}

impl<T: Copy> PartialEq for LastCall<T> {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    /// The function runs again only for an argument with other bits (`-0.0` is not
    /// `0.0`), and memos compare equal whatever they hold.
    #[test]
    fn calls_again_only_for_other_bits() {
        let calls = Cell::new(0);
        let memo = LastCall::<f64>::default();
        let f = |x: f64| {
            calls.set(calls.get() + 1);
            2.0 * x
        };
        assert_eq!(memo.get(1.5, f), 3.0);
        assert_eq!(memo.get(1.5, f), 3.0);
        assert_eq!(calls.get(), 1);
        assert_eq!(memo.get(-0.0, f).to_bits(), (-0.0f64).to_bits());
        assert_eq!(memo.get(0.0, f).to_bits(), 0.0f64.to_bits());
        assert_eq!(calls.get(), 3);
        assert_eq!(memo, LastCall::default());
    }
}
