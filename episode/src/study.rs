//! What the field study fixes for each of its machines, in one place: the pile it
//! dug, the ALC case it ran, where a dig starts, how long an episode may last, and
//! which policies the reduced pile is calibrated with. Every command, the gym envs,
//! Evaluate and the report take their defaults from here.

use loader_gym_plant::MachineParams;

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
    },
    StudySetup {
        machine: "st14",
        pile: "drift165_granite",
        alc: "case3",
        lip_to_toe_m: 1.5,
        episode_time_limit_s: 120.0,
        calibration_policies: &["case3", "saturated"],
    },
];

impl StudySetup {
    /// The setup of a machine preset by name.
    pub fn named(machine: &str) -> Option<&'static StudySetup> {
        STUDY_SETUPS.iter().find(|s| s.machine == machine)
    }

    /// The setup of a machine (by its name; a machine edited from a preset keeps it).
    pub fn of(machine: &MachineParams) -> Option<&'static StudySetup> {
        Self::named(&machine.name)
    }
}
