//! The revision table: the one home for what an env revision means. A revision
//! fixes every knob that changes what an env does beyond the plant's own code
//! (physics step, free-air steps, pressure search, the ALC's pose timeout,
//! observation scaling, reward shaping); it is keyed by its number and, where a
//! family differs, by machine and pile model. Entries are appended, never edited:
//! a published revision's trajectories are pinned by `tests/revisions.rs`.
//! Overrides on top of a revision make an env that is no published revision; its
//! spec says which knobs were overridden.

use loader_gym_plant::{PileModel, PressureSolve};

use crate::gym::error::{GymError, echo};

/// The knobs a revision fixes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Knobs {
    /// Observations mapped onto [-1, 1] by their bounds (else raw SI values).
    pub scaled_observations: bool,
    /// The payload reward paid as material is captured, settled at the end
    /// (potential-based shaping: every episode's return is unchanged).
    pub payload_reward_as_captured: bool,
    /// The env's ALC's time to reach a pose (driver and baseline) [s].
    pub alc_pose_timeout_s: f64,
    /// The env's ALC's time for a dig, entry to breakout (driver and baseline) [s];
    /// None for each policy preset's own.
    pub alc_dig_timeout_s: Option<f64>,
    /// Physics steps integrated as one while nothing touches the bucket (1: every step).
    pub free_air_steps: u32,
    /// How the supply finds its pressure.
    pub pressure_solve: PressureSolve,
    /// The plant's physics step [s]; None for the machine's own (`default_dt`).
    pub physics_step_s: Option<f64>,
}

/// One family's knobs where they differ from the revision's general ones.
#[derive(Debug, Clone, Copy)]
pub struct Exception {
    /// Machine preset name.
    pub machine: &'static str,
    /// Pile model.
    pub pile_model: PileModel,
    /// Its knobs.
    pub knobs: Knobs,
}

/// A published revision.
#[derive(Debug, Clone, Copy)]
pub struct Revision {
    /// Its number, from 1; also the gymnasium ids' version.
    pub number: u32,
    /// What changed against the revision before, for the Version History.
    pub changes: &'static str,
    /// The knobs of every family without an exception.
    pub knobs: Knobs,
    /// Families whose knobs differ.
    pub exceptions: &'static [Exception],
}

impl Revision {
    /// The knobs of one family.
    pub fn knobs_for(&self, machine: &str, pile_model: PileModel) -> Knobs {
        self.exceptions.iter().find(|e| e.machine == machine && e.pile_model == pile_model).map_or(self.knobs, |e| e.knobs)
    }
}

const R1: Knobs = Knobs {
    scaled_observations: false,
    payload_reward_as_captured: false,
    alc_pose_timeout_s: 15.0,
    alc_dig_timeout_s: None,
    free_air_steps: 1,
    pressure_solve: PressureSolve::Bracketed,
    physics_step_s: None,
};
const R2: Knobs = Knobs { scaled_observations: true, payload_reward_as_captured: true, ..R1 };
const R3: Knobs = Knobs { alc_pose_timeout_s: 30.0, ..R2 };
const R4: Knobs = Knobs { free_air_steps: 4, ..R3 };
const R5: Knobs = Knobs { pressure_solve: PressureSolve::Newton, ..R4 };
const R6_R520S_REDUCED: Knobs = Knobs { physics_step_s: Some(0.004), free_air_steps: 2, ..R5 };

/// Every published revision, oldest first. Append only.
pub const REVISIONS: &[Revision] = &[
    Revision {
        number: 1,
        changes: "The fidelity round's plant: digs vary and fail by physical causes (entry pose, floor, spill, face, \
                  heterogeneity, sensors), the R520S refitted to the field; raw SI observations; the ALC allows 15 s \
                  to reach a pose.",
        knobs: R1,
        exceptions: &[],
    },
    Revision {
        number: 2,
        changes: "Observations scaled onto [-1, 1] by the spec's bounds; the payload reward paid as material is \
                  captured and settled at the end (every episode's return as revision 1's).",
        knobs: R2,
        exceptions: &[],
    },
    Revision {
        number: 3,
        changes: "The ALC allows 30 s to reach a pose (the controller presets' value): 15 s timed out a loaded ST14's \
                  approach to the weighing pose.",
        knobs: R3,
        exceptions: &[],
    },
    Revision {
        number: 4,
        changes: "Four physics steps integrated as one while nothing touches the bucket (approach, lift, weighing); \
                  every digging step is a physics step as before. The rock piles step every physics step anyway.",
        knobs: R4,
        exceptions: &[],
    },
    Revision {
        number: 5,
        changes: "The supply's pressure found by Newton's method from the last step's pressure (to under 1 Pa, as the \
                  bracketed search): the same digs to that tolerance, not to the bit.",
        knobs: R5,
        exceptions: &[],
    },
    Revision {
        number: 6,
        changes: "The R520S on the reduced pile steps at 4 ms (was 2 ms) with free-air steps of 2 (8 ms, as before); \
                  every other family as revision 5. One number for every family from here on.",
        knobs: R5,
        exceptions: &[Exception { machine: "r520s", pile_model: PileModel::Reduced, knobs: R6_R520S_REDUCED }],
    },
];

/// The latest revision's number: what 0 means.
pub const LATEST_REVISION: u32 = REVISIONS[REVISIONS.len() - 1].number;

/// The revision a request names: 0 for the latest, else a published number.
pub fn revision(field: &str, number: u32) -> Result<&'static Revision, GymError> {
    let n = if number == 0 { LATEST_REVISION } else { number };
    REVISIONS.iter().find(|r| r.number == n).ok_or_else(|| {
        GymError::invalid(field, format!("{field} = {number}: allowed 0 (the latest, {LATEST_REVISION}) or 1 to {LATEST_REVISION}"))
    })
}

/// Knobs a request sets over its revision; None keeps the revision's.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    /// "raw" or "scaled".
    pub observation_scaling: Option<String>,
    /// The payload reward as captured.
    pub payload_reward_as_captured: Option<bool>,
    /// The ALC's pose timeout [s], 1 to 600.
    pub alc_pose_timeout_s: Option<f64>,
    /// The ALC's dig timeout [s], 1 to 600.
    pub alc_dig_timeout_s: Option<f64>,
    /// Free-air steps, 0 or 1 for every step, up to the machine's limit.
    pub free_air_steps: Option<u32>,
    /// "bracketed" or "newton".
    pub pressure_solve: Option<String>,
    /// The physics step [s], 0 for the machine's own.
    pub physics_step_s: Option<f64>,
}

impl Overrides {
    /// The names of the knobs set, in field order.
    pub fn names(&self) -> Vec<&'static str> {
        let set = [
            ("observation_scaling", self.observation_scaling.is_some()),
            ("payload_reward_as_captured", self.payload_reward_as_captured.is_some()),
            ("alc_pose_timeout_s", self.alc_pose_timeout_s.is_some()),
            ("alc_dig_timeout_s", self.alc_dig_timeout_s.is_some()),
            ("free_air_steps", self.free_air_steps.is_some()),
            ("pressure_solve", self.pressure_solve.is_some()),
            ("physics_step_s", self.physics_step_s.is_some()),
        ];
        set.into_iter().filter(|(_, s)| *s).map(|(n, _)| n).collect()
    }

    /// The first knob set that belongs to an env, not to the plant (what Evaluate,
    /// which runs a policy preset, cannot take).
    pub fn first_env_knob(&self) -> Option<&'static str> {
        self.names()
            .into_iter()
            .find(|n| matches!(*n, "observation_scaling" | "payload_reward_as_captured" | "alc_pose_timeout_s" | "alc_dig_timeout_s"))
    }

    /// `knobs` with these set over them; errors name `prefix.field` and the allowed
    /// values. The machine-dependent ranges (physics and free-air steps) are checked
    /// where the plant is known.
    pub fn apply(&self, prefix: &str, mut knobs: Knobs) -> Result<Knobs, GymError> {
        if let Some(s) = &self.observation_scaling {
            knobs.scaled_observations = match s.as_str() {
                "raw" => false,
                "scaled" => true,
                other => {
                    let f = format!("{prefix}.observation_scaling");
                    return Err(GymError::invalid(&f, format!("{f} = {}: allowed raw, scaled", echo(other))));
                }
            };
        }
        if let Some(b) = self.payload_reward_as_captured {
            knobs.payload_reward_as_captured = b;
        }
        if let Some(t) = self.alc_pose_timeout_s {
            knobs.alc_pose_timeout_s = timeout(prefix, "alc_pose_timeout_s", t)?;
        }
        if let Some(t) = self.alc_dig_timeout_s {
            knobs.alc_dig_timeout_s = Some(timeout(prefix, "alc_dig_timeout_s", t)?);
        }
        if let Some(n) = self.free_air_steps {
            knobs.free_air_steps = n.max(1);
        }
        if let Some(s) = &self.pressure_solve {
            let f = format!("{prefix}.pressure_solve");
            knobs.pressure_solve = PressureSolve::from_name(s)
                .ok_or_else(|| GymError::invalid(&f, format!("{f} = {}: allowed {}", echo(s), PressureSolve::NAMES.join(", "))))?;
        }
        if let Some(dt) = self.physics_step_s {
            knobs.physics_step_s = if dt == 0.0 { None } else { Some(dt) };
        }
        Ok(knobs)
    }
}

/// An ALC timeout `t` set as `prefix.name`, checked to lie in [1, 600] s.
fn timeout(prefix: &str, name: &str, t: f64) -> Result<f64, GymError> {
    let f = format!("{prefix}.{name}");
    if !(t.is_finite() && (1.0..=600.0).contains(&t)) {
        return Err(GymError::invalid(&f, format!("{f} = {t}: allowed [1, 600]")));
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_run_from_one_without_gaps_and_zero_is_the_latest() {
        for (k, r) in REVISIONS.iter().enumerate() {
            assert_eq!(r.number as usize, k + 1);
            // One line of single-spaced text (the docs and ServerInfo show it as is).
            assert!(!r.changes.contains("  ") && !r.changes.contains('\n'), "revision {}: {:?}", r.number, r.changes);
        }
        assert_eq!(revision("revision", 0).unwrap().number, LATEST_REVISION);
        assert_eq!(revision("revision", 3).unwrap().number, 3);
        let e = revision("config.revision", LATEST_REVISION + 1).unwrap_err();
        assert_eq!(e.field(), Some("config.revision"));
        assert!(e.to_string().contains(&format!("allowed 0 (the latest, {LATEST_REVISION}) or 1 to {LATEST_REVISION}")), "{e}");
    }

    #[test]
    fn an_exception_applies_to_its_family_only() {
        let r6 = revision("r", 6).unwrap();
        assert_eq!(r6.knobs_for("r520s", PileModel::Reduced).physics_step_s, Some(0.004));
        assert_eq!(r6.knobs_for("r520s", PileModel::Rocks), R5);
        assert_eq!(r6.knobs_for("st14", PileModel::Reduced), R5);
    }

    #[test]
    fn overrides_name_what_they_set_and_refuse_bad_values_by_field() {
        let o = Overrides { pressure_solve: Some("bracketed".into()), alc_pose_timeout_s: Some(20.0), ..Default::default() };
        assert_eq!(o.names(), ["alc_pose_timeout_s", "pressure_solve"]);
        let k = o.apply("config.overrides", R5).unwrap();
        assert_eq!((k.pressure_solve, k.alc_pose_timeout_s), (PressureSolve::Bracketed, 20.0));
        let bad = Overrides { observation_scaling: Some("log".into()), ..Default::default() }.apply("config.overrides", R5).unwrap_err();
        assert_eq!(bad.field(), Some("config.overrides.observation_scaling"));
        let bad = Overrides { alc_pose_timeout_s: Some(f64::NAN), ..Default::default() }.apply("o", R5).unwrap_err();
        assert!(bad.to_string().contains("o.alc_pose_timeout_s = NaN: allowed [1, 600]"), "{bad}");
        let dig = Overrides { alc_dig_timeout_s: Some(90.0), ..Default::default() };
        assert_eq!((dig.names(), dig.first_env_knob()), (vec!["alc_dig_timeout_s"], Some("alc_dig_timeout_s")));
        assert_eq!(dig.apply("o", R5).unwrap().alc_dig_timeout_s, Some(90.0));
        for t in [0.5, 601.0, f64::INFINITY] {
            let bad = Overrides { alc_dig_timeout_s: Some(t), ..Default::default() }.apply("o", R5).unwrap_err();
            assert_eq!(bad.field(), Some("o.alc_dig_timeout_s"));
            assert!(bad.to_string().contains(&format!("o.alc_dig_timeout_s = {t}: allowed [1, 600]")), "{bad}");
        }
    }
}
