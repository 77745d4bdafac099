//! The plant's own health check after every physics step: a non-finite or
//! physically impossible state ends the episode with a reason instead of a panic.

use crate::error::EndReason;
use crate::state::State;

/// Why the state cannot go on, if it cannot.
pub(crate) fn check_state(s: &State) -> Option<EndReason> {
    let values = [
        s.x,
        s.speed,
        s.boom_ext,
        s.bucket_ext,
        s.mass,
        s.volume,
        s.pile_force,
        s.boom_sol.force,
        s.bucket_sol.force,
        s.boom_sol.cap_pa,
        s.bucket_sol.cap_pa,
    ];
    if values.iter().any(|v| !v.is_finite()) {
        return Some(EndReason::NonFinite);
    }
    if s.x.abs() > 200.0 || s.speed.abs() > 30.0 || s.mass < -1.0 || s.boom_sol.cap_pa.abs() > 1e9 {
        return Some(EndReason::Diverged);
    }
    None
}
