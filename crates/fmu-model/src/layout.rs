//! The continuous-state vector a variable table declares (the states of Model Exchange).

use crate::model::{Kind, Model, ModelExchangeInfo};

/// The continuous-state vector of `M`: for each variable that is the derivative of a
/// state (`derivative_of`), in table order, the value references (state, derivative).
/// An error names a derivative whose state does not exist, is no Real, or is already the
/// state of another derivative.
pub fn state_layout<M: Model>() -> Result<Vec<(u32, u32)>, String> {
    let vars = M::variables();
    let mut layout: Vec<(u32, u32)> = Vec::new();
    for (d, var) in vars.iter().enumerate() {
        let Some(state) = var.derivative_of else {
            continue;
        };
        let s = vars.iter().position(|v| v.name == state).ok_or_else(|| {
            format!(
                "\"{}\": derivative of \"{state}\", no such variable",
                var.name
            )
        })?;
        if vars[s].value.kind() != Kind::Real || var.value.kind() != Kind::Real {
            return Err(format!(
                "\"{}\" and its state \"{state}\" must both be Reals",
                var.name
            ));
        }
        if layout.iter().any(|&(x, _)| x as usize == s) {
            return Err(format!("\"{state}\" is the state of two derivatives"));
        }
        layout.push((s as u32, d as u32));
    }
    Ok(layout)
}

/// `M`'s Model Exchange declaration, checked against its variable table: the number of
/// states is that of the derivatives of the table. What every layer's Model Exchange
/// instantiation checks before it creates an instance.
pub fn check_model_exchange<M: Model>() -> Result<&'static ModelExchangeInfo, String> {
    let info =
        M::model_exchange().ok_or_else(|| "this FMU provides Co-Simulation only".to_owned())?;
    let n = state_layout::<M>()?.len();
    if n != info.number_of_states {
        return Err(format!(
            "internal error: the model declares {} continuous states, its variable table has \
             {n} derivatives",
            info.number_of_states
        ));
    }
    Ok(info)
}
