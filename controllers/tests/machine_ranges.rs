//! Gains and targets checked against the machine they drive (#50 item 9): every
//! preset and the field study's own tuning values pass; a gain that only switches
//! the valve, or a target the machine can never sense, is refused naming the field
//! and this machine's range.

use loader_gym_controllers::{AlcParams, alc_preset, policies_for};
use loader_gym_plant::machine_preset;

fn preset(machine: &str, policy: &str) -> (AlcParams, loader_gym_plant::MachineParams) {
    let m = machine_preset(machine).unwrap();
    (alc_preset(&m, policy).unwrap(), m)
}

#[test]
fn every_preset_and_the_studys_values_pass_on_their_machine() {
    for name in ["r520s", "st14"] {
        let m = machine_preset(name).unwrap();
        for policy in policies_for(&m) {
            alc_preset(&m, policy).unwrap().validate_for("policy", &m).unwrap();
        }
    }
    // The paper's untuned Case 1 gain (1e-5, the valve saturated all dig), the ST14's
    // doubled kA (2e-9) and its highest target (11 MN).
    let (p, m) = preset("r520s", "case1");
    p.with("kp", 1e-5).unwrap().validate_for("policy", &m).unwrap();
    let (p, m) = preset("st14", "case3");
    p.with("kp", 2e-9).unwrap().with("target", 11e6).unwrap().validate_for("policy", &m).unwrap();
}

#[test]
fn a_switching_gain_or_an_unsensable_target_is_refused_with_this_machines_range() {
    let (p, m) = preset("st14", "case3");
    let err = p.with("kp", 1e-6).unwrap().validate_for("policy", &m).unwrap_err().to_string();
    assert!(err.contains("policy.law.law.kp") && err.contains("0 to 3.758e-7 on this machine"), "{err}");
    let err = p.with("target", 30e6).unwrap().validate_for("policy", &m).unwrap_err().to_string();
    assert!(err.contains("policy.law.law.target") && err.contains("twice its largest sensed boom force"), "{err}");
    let (p, m) = preset("r520s", "case2");
    let err = p.with("ki", 1e-3).unwrap().validate_for("policy", &m).unwrap_err().to_string();
    assert!(err.contains("policy.law.law.ki") && err.contains("4.921e-4"), "{err}");
    // The same gain is fine on the R520S (its force is 50 times smaller).
    let (p, m) = preset("r520s", "case1");
    p.with("kp", 1e-6).unwrap().validate_for("policy", &m).unwrap();
}
