//! The plant's own health check after every physics step: a non-finite or
//! physically impossible state ends the episode with a reason instead of a panic.

use crate::error::EndReason;
use crate::state::State;

/// Why the state cannot go on, if it cannot.
#[inline]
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
    // x * 0 is NaN exactly when x is infinite or NaN, and a sum of zeros is zero:
    // one test for all of them, without a branch for each.
    if values.iter().fold(0.0, |sum, v| sum + v * 0.0).is_nan() {
        return Some(EndReason::NonFinite);
    }
    if s.x.abs() > 200.0 || s.speed.abs() > 30.0 || s.mass < -1.0 || s.boom_sol.cap_pa.abs() > 1e9 {
        return Some(EndReason::Diverged);
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Plant, PlantParams, machine_preset, pile_preset};

    fn state() -> State {
        let params = PlantParams::new(machine_preset("st14").unwrap(), pile_preset("drift165_granite").unwrap());
        Plant::new(params, 1).unwrap().state.clone()
    }

    #[test]
    fn any_checked_value_that_is_not_finite_ends_the_episode_and_large_finite_ones_do_not() {
        let setters: [fn(&mut State, f64); 11] = [
            |s, v| s.x = v,
            |s, v| s.speed = v,
            |s, v| s.boom_ext = v,
            |s, v| s.bucket_ext = v,
            |s, v| s.mass = v,
            |s, v| s.volume = v,
            |s, v| s.pile_force = v,
            |s, v| s.boom_sol.force = v,
            |s, v| s.bucket_sol.force = v,
            |s, v| s.boom_sol.cap_pa = v,
            |s, v| s.bucket_sol.cap_pa = v,
        ];
        assert_eq!(check_state(&state()), None);
        for (k, set) in setters.iter().enumerate() {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut s = state();
                set(&mut s, bad);
                assert_eq!(check_state(&s), Some(EndReason::NonFinite), "value {k} = {bad}");
            }
            // Huge but finite: never taken for non-finite (x * 0 stays 0).
            let mut s = state();
            set(&mut s, f64::MAX);
            assert_ne!(check_state(&s), Some(EndReason::NonFinite), "value {k} = f64::MAX");
        }
    }
}
