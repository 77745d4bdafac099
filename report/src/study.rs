//! The field study's experiments as data: which machine, which piles, which policy
//! variants, which is the baseline. `study()` is the default set; a TOML file of the
//! same shape (`loader-gym reproduce --print-config`) replaces it.

use loader_gym_controllers::{AdmittanceLaw, AlcParams, DigLaw, alc_preset};
use loader_gym_plant::{MachineParams, machine_preset};
use serde::{Deserialize, Serialize};

/// One policy configuration in an experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// Label in tables and legends.
    pub label: String,
    /// Pile preset.
    pub pile: String,
    /// The policy.
    pub policy: AlcParams,
}

/// A comparison of variants on one machine.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Short id, used in file names.
    pub id: String,
    /// Title.
    pub title: String,
    /// Machine preset.
    pub machine: String,
    /// Index of the variant the others are compared against.
    pub baseline: usize,
    /// The variants.
    pub variants: Vec<Variant>,
}

/// How many digs, from which seed, of which experiments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    /// Digs per variant.
    pub episodes: u64,
    /// First seed; dig i of every variant uses seed + i (common random numbers).
    pub seed: u64,
    /// Distance from the lip to the pile's toe at the start [m].
    pub lip_to_toe_m: f64,
    /// The plant's physics step [s], [0.0005, 0.005]; unset for each machine's
    /// default (R520S 2 ms, ST14 5 ms).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub physics_step_s: Option<f64>,
    /// The experiments.
    pub experiment: Vec<Experiment>,
}

fn preset(machine: &MachineParams, name: &str) -> AlcParams {
    alc_preset(machine, name).expect("the study names presets that exist for its machines")
}

fn variant(label: &str, pile: &str, policy: AlcParams) -> Variant {
    Variant { label: label.into(), pile: pile.into(), policy }
}

fn edit_law(mut p: AlcParams, f: impl FnOnce(&mut AdmittanceLaw)) -> AlcParams {
    if let DigLaw::Admittance { law, .. } = &mut p.law {
        f(law);
    }
    p
}

fn set_kp(p: AlcParams, value: f64) -> AlcParams {
    edit_law(p, |law| match law {
        AdmittanceLaw::OneSidedP { kp, .. } | AdmittanceLaw::Pi { kp, .. } | AdmittanceLaw::TwoSidedP { kp, .. } => *kp = value,
    })
}

fn set_target(p: AlcParams, value: f64) -> AlcParams {
    edit_law(p, |law| match law {
        AdmittanceLaw::OneSidedP { target, .. } | AdmittanceLaw::Pi { target, .. } | AdmittanceLaw::TwoSidedP { target, .. } => {
            *target = value
        }
    })
}

fn set_ki(p: AlcParams, value: f64) -> AlcParams {
    edit_law(p, |law| {
        if let AdmittanceLaw::Pi { ki, .. } = law {
            *ki = value;
        }
    })
}

/// The field study's experiments with `episodes` digs per variant.
pub fn study(episodes: u64) -> Study {
    let r = machine_preset("r520s").expect("preset");
    let s = machine_preset("st14").expect("preset");
    let q = "queens_limestone";
    let g = "drift165_granite";
    let l = "drift159_limestone";
    let exp = |id: &str, title: &str, machine: &str, variants: Vec<Variant>| Experiment {
        id: id.into(),
        title: title.into(),
        machine: machine.into(),
        baseline: 0,
        variants,
    };
    let with_brake = |brake: f64| AlcParams { brake, ..preset(&r, "case2") };
    Study {
        episodes,
        seed: 1,
        lip_to_toe_m: 1.5,
        physics_step_s: None,
        experiment: vec![
            exp(
                "r520s_policies",
                "R520S, outdoor limestone: saturated vs Case 1 (one-sided P) vs Case 2 (PI)",
                "r520s",
                vec![
                    variant("saturated", q, preset(&r, "saturated")),
                    variant("case1", q, preset(&r, "case1")),
                    variant("case2", q, preset(&r, "case2")),
                ],
            ),
            exp(
                "r520s_case1_gain",
                "R520S, Case 1 gain kp (fT = 80 kN)",
                "r520s",
                [1e-5, 5e-6, 1e-6].iter().map(|&k| variant(&format!("kp {k:e}"), q, set_kp(preset(&r, "case1"), k))).collect(),
            ),
            exp(
                "r520s_case1_target",
                "R520S, Case 1 target fT (kp = 1e-6)",
                "r520s",
                [88e3, 80e3]
                    .iter()
                    .map(|&t| variant(&format!("fT {} kN", t / 1e3), q, set_target(set_kp(preset(&r, "case1"), 1e-6), t)))
                    .collect(),
            ),
            exp(
                "r520s_case2_ki",
                "R520S, Case 2 integral gain ki",
                "r520s",
                [1.0e-7, 1.15e-7, 1.2e-7].iter().map(|&k| variant(&format!("ki {k:e}"), q, set_ki(preset(&r, "case2"), k))).collect(),
            ),
            exp(
                "r520s_brake",
                "R520S, Case 2 at brake levels (full throttle)",
                "r520s",
                [0.5, 0.0, 0.25, 0.75].iter().map(|&b| variant(&format!("brake {:.0} %", b * 100.0), q, with_brake(b))).collect(),
            ),
            exp(
                "st14_target",
                "ST14, Drift 165 granite: Case 3 target fT (paper units, MN)",
                "st14",
                [11e6, 10e6, 9.5e6, 9e6]
                    .iter()
                    .map(|&t| variant(&format!("fT {} MN", t / 1e6), g, set_target(preset(&s, "case3"), t)))
                    .collect(),
            ),
            exp(
                "st14_gain",
                "ST14, Drift 165 granite: Case 3 gain kA ((m/s)/MN)",
                "st14",
                [1e-9, 2e-9].iter().map(|&k| variant(&format!("kA {}", k * 1e6), g, set_kp(preset(&s, "case3"), k))).collect(),
            ),
            exp(
                "st14_operator",
                "ST14, Drift 165 granite: tuned ALC vs the operator models",
                "st14",
                vec![
                    variant("operator", g, preset(&s, "operator")),
                    variant("expert", g, preset(&s, "expert")),
                    variant("ALC case3", g, preset(&s, "case3")),
                ],
            ),
            exp(
                "st14_rock",
                "ST14, Case 3: Drift 159 limestone vs Drift 165 granite",
                "st14",
                vec![variant("drift159 limestone", l, preset(&s, "case3")), variant("drift165 granite", g, preset(&s, "case3"))],
            ),
        ],
    }
}
