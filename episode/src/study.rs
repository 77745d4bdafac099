//! What the field study fixes for each of its machines, in one place: the pile it
//! dug, the ALC case it ran, where a dig starts, how long an episode may last, and
//! which policies the reduced pile is calibrated with. Every command, the gym envs,
//! Evaluate and the report take their defaults from here.

use loader_gym_plant::{MachineParams, PileModel, PlantConfig, PlantParams};

/// One machine's study setup.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudySetup {
    /// Machine preset name.
    pub machine: &'static str,
    /// The pile the study dug with this machine (pile preset name).
    pub pile: &'static str,
    /// The ALC case the study ran on this machine (policy preset name).
    pub alc: &'static str,
    /// Distance from the lip to the pile's toe where a dig starts [m]. Estimate: 1.5 m,
    /// room to reach the entry pose before the bucket meets the toe.
    pub lip_to_toe_m: f64,
    /// Longest episode [s]: beyond every phase's own time limit (entry pose, approach,
    /// dig, weighing pose, settle, weigh), so only a controller without limits meets it.
    pub episode_time_limit_s: f64,
    /// Policies the reduced pile is calibrated with against the rock pile.
    pub calibration_policies: &'static [&'static str],
    /// The other piles the study dug with this machine (pile preset names).
    pub other_piles: &'static [&'static str],
}

/// The study's setups: the Kubota R520S on the Queen's limestone pile (Cases 1 and
/// 2), the Atlas Copco ST14 on Drift 165 granite (Case 3).
pub const STUDY_SETUPS: [StudySetup; 2] = [
    StudySetup {
        machine: "r520s",
        pile: "queens_limestone",
        alc: "case2",
        lip_to_toe_m: 1.5,
        episode_time_limit_s: 120.0,
        calibration_policies: &["case2", "saturated"],
        other_piles: &[],
    },
    StudySetup {
        machine: "st14",
        pile: "drift165_granite",
        alc: "case3",
        lip_to_toe_m: 1.5,
        episode_time_limit_s: 120.0,
        calibration_policies: &["case3", "saturated"],
        // The study tuned the ST14's ALC on Drift 159.
        other_piles: &["drift159_limestone"],
    },
];

impl StudySetup {
    /// The setup of a machine preset by name.
    pub fn named(machine: &str) -> Option<&'static StudySetup> {
        STUDY_SETUPS.iter().find(|s| s.machine == machine)
    }

    /// The setup of the machine the study dug a pile preset with.
    pub fn of_pile(pile: &str) -> Option<&'static StudySetup> {
        STUDY_SETUPS.iter().find(|s| s.pile == pile || s.other_piles.contains(&pile))
    }

    /// The setup of a machine (by its name; a machine edited from a preset keeps it).
    pub fn of(machine: &MachineParams) -> Option<&'static StudySetup> {
        Self::named(&machine.name)
    }

    /// The study's plant: the machine on its study pile (as `pile_model`), starting
    /// the study's distance from the toe.
    pub fn plant_params(&self, pile_model: PileModel) -> PlantParams {
        let config = PlantConfig {
            machine: Some(self.machine.into()),
            pile: Some(self.pile.into()),
            pile_model: Some(pile_model.name().into()),
            ..Default::default()
        };
        let mut p = config.into_params().expect("the study's machines and piles are presets");
        p.initial.lip_to_toe_m = self.lip_to_toe_m;
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_setup_names_presets_and_starts_at_its_distance() {
        for s in &STUDY_SETUPS {
            for model in [PileModel::Reduced, PileModel::Rocks] {
                let p = s.plant_params(model);
                assert_eq!((p.machine.name.as_str(), p.pile.name.as_str(), p.pile_model), (s.machine, s.pile, model));
                assert_eq!(p.initial.lip_to_toe_m, s.lip_to_toe_m);
                p.validate().unwrap();
            }
        }
    }
}
