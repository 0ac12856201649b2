//! Helpers shared by the unit tests of the arm's modules.

use super::modes::JointMode;
use super::params::JointModel;

pub(super) const MODELS: [JointModel; 4] = [
    JointModel::Rigid,
    JointModel::Friction,
    JointModel::Backlash,
    JointModel::Flexible,
];

/// The modes a joint of model `m` can be in.
pub(super) fn modes_of(m: JointModel) -> Vec<JointMode> {
    use JointMode::*;
    match m {
        JointModel::Rigid => vec![Rigid],
        JointModel::Friction => vec![SlidingPos, SlidingNeg, Stuck],
        JointModel::Backlash => vec![Free, ContactPos, ContactNeg],
        JointModel::Flexible => vec![Flexible],
    }
}

/// Uniform numbers in [-1, 1) (xorshift64): reproducible test data.
pub(super) fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}
