//! The derivatives of a model's unknowns with respect to a Real parameter, by finite
//! differences of the initialized model: what an export layer answers for a parameter
//! known of a directional derivative in Initialization Mode (the parameters are
//! dependencies of the initial unknowns), the same in every FMI version.

use crate::model::{Model, Value, Variable};

/// The relative step of the central difference: the cube root of the machine epsilon,
/// which balances truncation (`step^2`) against rounding (`eps / step`): a relative error
/// of about 1e-10 on a smooth unknown.
pub const CENTRAL_STEP: f64 = 6.055_454_452_393_343e-6;
/// The relative step of a one-sided difference, where the parameter's range ends within
/// a central step: the square root of the machine epsilon (error about 1e-8).
pub const ONE_SIDED_STEP: f64 = 1.490_116_119_384_765_6e-8;

/// d unknowns / d parameter `vr` (a Real parameter; the unknowns Reals): `model` with
/// the parameter moved by `+-CENTRAL_STEP max(|p|, 1)` and initialized by `initialize`
/// (as the end of initialization would), central difference; one-sided (by
/// `ONE_SIDED_STEP`) where the declared range or the model's checks refuse a side. The
/// error names the parameter.
pub fn parameter_column<M: Model>(
    model: &M,
    vr: u32,
    unknowns: &[u32],
    initialize: impl Fn(M) -> Result<M, String>,
) -> Result<Vec<f64>, String> {
    let var = &M::variables()[vr as usize];
    let Value::Real(access) = &var.value else {
        return Err(format!("\"{}\" is no Real", var.name));
    };
    let p = (access.get)(model);
    let scale = p.abs().max(1.0);
    let fail = |why: String| format!("d/d \"{}\" (value reference {vr}) at {p}: {why}", var.name);
    let at = |x: f64| -> Result<Vec<f64>, String> {
        if var.min.is_some_and(|lo| x < lo) || var.max.is_some_and(|hi| x > hi) {
            return Err(format!("{x} is outside the declared range"));
        }
        unknowns_at(model, var, x, unknowns, &initialize)
    };
    let h = CENTRAL_STEP * scale;
    match (at(p + h), at(p - h)) {
        (Ok(up), Ok(down)) => Ok(difference(&up, &down, 2.0 * h)),
        (up, down) => {
            let h = ONE_SIDED_STEP * scale;
            let centre = at(p).map_err(&fail)?;
            match (up.and(at(p + h)), down.and(at(p - h))) {
                (Ok(up), _) => Ok(difference(&up, &centre, h)),
                (_, Ok(down)) => Ok(difference(&centre, &down, h)),
                (Err(e), _) => Err(fail(format!("no side can be evaluated: {e}"))),
            }
        }
    }
}

/// The unknowns of `model` initialized with parameter `var` set to `x`.
fn unknowns_at<M: Model>(
    model: &M,
    var: &Variable<M>,
    x: f64,
    unknowns: &[u32],
    initialize: &impl Fn(M) -> Result<M, String>,
) -> Result<Vec<f64>, String> {
    let Value::Real(access) = &var.value else {
        unreachable!("a Real parameter");
    };
    let set = access.set.ok_or("the parameter has no setter")?;
    let mut base = model.clone();
    set(&mut base, x);
    let mut m = initialize(base)?;
    m.update_outputs();
    let vars = M::variables();
    let mut out = Vec::with_capacity(unknowns.len());
    for &u in unknowns {
        match &vars[u as usize].value {
            Value::Real(a) => out.push((a.get)(&m)),
            _ => return Err(format!("\"{}\" is no Real", vars[u as usize].name)),
        }
    }
    Ok(out)
}

/// `(a - b) / width`, element by element.
fn difference(a: &[f64], b: &[f64], width: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| (x - y) / width).collect()
}
