//! The field study's qualitative findings, each checked on the report's own digs and
//! listed as reproduced or not yet, with the numbers that decide it. A finding whose
//! experiment is not in the run (`--only`) is left out.

use loader_gym_controllers::{Cause, DigMetrics, Summary};

use crate::field::FIELD_R520S;
use crate::run::ExperimentResult;

/// One finding and what the simulation shows of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// What the field study reports.
    pub claim: &'static str,
    /// True when the simulation shows it.
    pub reproduced: bool,
    /// The numbers behind the verdict.
    pub evidence: String,
}

fn digs<'a>(results: &'a [ExperimentResult], id: &str, label: &str) -> Option<&'a [DigMetrics]> {
    let e = results.iter().find(|r| r.experiment.id == id)?;
    e.variants.iter().find(|v| v.variant.label == label).map(|v| v.digs.as_slice())
}

fn labels<'a>(results: &'a [ExperimentResult], id: &str) -> Option<Vec<(&'a str, Summary)>> {
    let e = results.iter().find(|r| r.experiment.id == id)?;
    Some(e.variants.iter().map(|v| (v.variant.label.as_str(), Summary::of(&v.digs))).collect())
}

fn finding(claim: &'static str, reproduced: bool, evidence: String) -> Option<Finding> {
    Some(Finding { claim, reproduced, evidence })
}

fn failures(d: &[DigMetrics]) -> usize {
    d.iter().filter(|m| !m.success()).count()
}

/// A finding's check: `None` when the run lacks its experiments.
type Check = fn(&[ExperimentResult]) -> Option<Finding>;

/// Every finding the run's experiments can speak to.
pub fn findings(results: &[ExperimentResult]) -> Vec<Finding> {
    let checks: [Check; 14] = [
        every_policy_fails,
        entry_failures_are_floor_or_spill,
        saturated_spreads,
        pi_loads_more,
        case1_slow,
        saturated_long_tail,
        case1_gain,
        case1_target,
        case2_ki,
        brake,
        brake_peak,
        st14_target,
        st14_gain,
        st14_operator_and_rock,
    ];
    checks.iter().filter_map(|c| c(results)).collect()
}

fn every_policy_fails(r: &[ExperimentResult]) -> Option<Finding> {
    let d: Vec<(&str, &[DigMetrics])> =
        ["saturated", "case1", "case2"].iter().map(|p| Some((*p, digs(r, "r520s_policies", p)?))).collect::<Option<_>>()?;
    let ok = d.iter().all(|(_, d)| failures(d) > 0 && failures(d) * 3 < d.len());
    let ev = d.iter().map(|(p, d)| format!("{p} {} of {}", failures(d), d.len())).collect::<Vec<_>>().join(", ");
    finding("R520S: every policy fails now and then, in fewer than a third of its digs", ok, format!("failed: {ev}"))
}

fn entry_failures_are_floor_or_spill(r: &[ExperimentResult]) -> Option<Finding> {
    let e = r.iter().find(|e| e.experiment.id == "r520s_policies" || e.experiment.id == "st14_operator")?;
    let all: Vec<&DigMetrics> = r.iter().flat_map(|e| e.variants.iter().flat_map(|v| v.digs.iter())).collect();
    let entry: Vec<&&DigMetrics> = all.iter().filter(|d| d.outcome_label().starts_with("entry force never reached")).collect();
    let physical = entry.iter().filter(|d| matches!(d.cause, Some(Cause::FloorStrike | Cause::Spillage))).count();
    let _ = e;
    finding(
        "Both machines: failed digs never crossed the entry force, the bucket striking the floor (unloading the front axle) or riding on spill",
        !entry.is_empty() && physical * 2 > entry.len(),
        format!("{} entry failures in the run, {physical} by floor strike or spillage", entry.len()),
    )
}

fn saturated_spreads(r: &[ExperimentResult]) -> Option<Finding> {
    let sat = Summary::of(digs(r, "r520s_policies", "saturated")?).payload_weighed_kg;
    let pi = Summary::of(digs(r, "r520s_policies", "case2")?).payload_weighed_kg;
    let field = FIELD_R520S[0].md_ok.1;
    finding(
        "R520S: saturated digging's payload is widely spread (field sd 254 kg), the PI's tight",
        sat.sd > field / 1.5 && sat.sd < 1.5 * field && sat.sd >= 1.5 * pi.sd,
        format!("payload sd: saturated {:.0} kg, PI {:.0} kg", sat.sd, pi.sd),
    )
}

fn pi_loads_more(r: &[ExperimentResult]) -> Option<Finding> {
    let sat = Summary::of(digs(r, "r520s_policies", "saturated")?).payload_weighed_kg;
    let pi = Summary::of(digs(r, "r520s_policies", "case2")?).payload_weighed_kg;
    finding(
        "R520S: the PI ALC (Case 2) loads more than saturated digging",
        pi.mean > sat.mean,
        format!("Md: PI {:.0} kg, saturated {:.0} kg", pi.mean, sat.mean),
    )
}

fn case1_slow(r: &[ExperimentResult]) -> Option<Finding> {
    let c1 = Summary::of(digs(r, "r520s_policies", "case1")?).dig_time_s;
    let sat = Summary::of(digs(r, "r520s_policies", "saturated")?).dig_time_s;
    finding(
        "R520S: Case 1 (one-sided P) is slow, its stalls recovered by stuck handling",
        c1.mean >= 2.0 * sat.mean,
        format!("td: Case 1 {:.1} s, saturated {:.1} s (field 25.7 and 6.2 s)", c1.mean, sat.mean),
    )
}

fn saturated_long_tail(r: &[ExperimentResult]) -> Option<Finding> {
    let sat = Summary::of(digs(r, "r520s_policies", "saturated")?).dig_time_s;
    finding(
        "R520S: saturated digging's dig time has a long tail (field 6.2 +- 12.6 s)",
        sat.sd > 0.5 * sat.mean,
        format!("td {:.2} +- {:.2} s: the bucket curls at pump speed and never stalls at the relief", sat.mean, sat.sd),
    )
}

fn case1_gain(r: &[ExperimentResult]) -> Option<Finding> {
    let s = labels(r, "r520s_case1_gain")?;
    let sat: Vec<f64> = s.iter().map(|(_, s)| s.saturation_fraction.mean).collect();
    let ok = sat.windows(2).all(|w| w[0] > w[1]) && sat.last().is_some_and(|&x| x < 0.1);
    finding(
        "R520S: Case 1's valve saturates at kp 1e-5, mostly at 5e-6, and uses the range between deadband and full at 1e-6",
        ok,
        format!(
            "saturation {}",
            s.iter().map(|(l, s)| format!("{l}: {:.0} %", 100.0 * s.saturation_fraction.mean)).collect::<Vec<_>>().join(", ")
        ),
    )
}

fn case1_target(r: &[ExperimentResult]) -> Option<Finding> {
    let s = labels(r, "r520s_case1_target")?;
    let (hi, lo) = (s.first()?.1.dig_time_s.mean, s.last()?.1.dig_time_s.mean);
    finding("R520S: lowering Case 1's target from 88 to 80 kN curls earlier", lo < hi, format!("td {hi:.1} s at 88 kN, {lo:.1} s at 80 kN"))
}

fn case2_ki(r: &[ExperimentResult]) -> Option<Finding> {
    let s = labels(r, "r520s_case2_ki")?;
    let td: Vec<f64> = s.iter().map(|(_, s)| s.dig_time_s.mean).collect();
    let spread = td.iter().cloned().fold(f64::MIN, f64::max) - td.iter().cloned().fold(f64::MAX, f64::min);
    finding(
        "R520S: Case 2's integral gain matters (too low: fS hovers at fT and the dig stalls)",
        spread > 0.1 * td[0],
        format!("td over ki 1e-7..1.2e-7: {td:.2?} s; ki * Efmax is about 1.5e-4 m/s at the paper's gains, too small to matter here"),
    )
}

fn brake(r: &[ExperimentResult]) -> Option<Finding> {
    let s = labels(r, "r520s_brake")?;
    let at = |l: &str| s.iter().find(|(x, _)| x.starts_with(l)).map(|(_, s)| s.clone());
    let (half, none) = (at("brake 50 %")?, at("brake 0 %")?);
    finding(
        "R520S: too little brake and the thrust stalls the dig (fS past the actuators' lifting capacity)",
        none.success_rate < half.success_rate,
        format!("success {:.0} % without brake, {:.0} % at 50 %", 100.0 * none.success_rate, 100.0 * half.success_rate),
    )
}

fn brake_peak(r: &[ExperimentResult]) -> Option<Finding> {
    let e = r.iter().find(|e| e.experiment.id == "r520s_brake")?;
    let half = e.variants.iter().find(|v| v.variant.label.starts_with("brake 50 %"))?;
    let mut peaks: Vec<f64> = half.digs.iter().filter(|d| d.success()).map(|d| d.peak_boom_force).collect();
    peaks.sort_by(f64::total_cmp);
    let median = peaks.get(peaks.len() / 2).copied()?;
    finding(
        "R520S: about 50 % brake keeps the peak reaction force under 100 kN",
        median < 100e3,
        format!(
            "median peak fS at 50 % brake {:.0} kN: the curl reaction, which carries the field's dig work, loads the boom through the lip",
            median / 1e3
        ),
    )
}

fn st14_target(r: &[ExperimentResult]) -> Option<Finding> {
    let s = labels(r, "st14_target")?;
    let td: Vec<f64> = s.iter().map(|(_, s)| s.dig_time_s.mean).collect();
    let sat: Vec<f64> = s.iter().map(|(_, s)| s.saturation_fraction.mean).collect();
    let ok_last = s.last()?.1.success_rate;
    let longer = td.windows(2).take(s.len() - 2).all(|w| w[0] < w[1]);
    let less_sat = sat.windows(2).all(|w| w[0] >= w[1]);
    finding(
        "ST14: lowering fT lengthens the dig and lowers valve saturation; at the lowest targets the dig stalls and fails",
        longer && less_sat && ok_last <= 0.5,
        s.iter()
            .map(|(l, s)| {
                format!(
                    "{l}: td {:.1} s, {:.0} % saturated, {:.0} % ok",
                    s.dig_time_s.mean,
                    100.0 * s.saturation_fraction.mean,
                    100.0 * s.success_rate
                )
            })
            .collect::<Vec<_>>()
            .join("; "),
    )
}

fn st14_gain(r: &[ExperimentResult]) -> Option<Finding> {
    let s = labels(r, "st14_gain")?;
    let (base, doubled) = (s.first()?.1.saturation_fraction.mean, s.last()?.1.saturation_fraction.mean);
    finding(
        "ST14: doubling kA from 0.001 to 0.002 saturates the valve almost always",
        doubled > 0.6 && base < 0.2,
        format!("saturation {:.0} % -> {:.0} %", 100.0 * base, 100.0 * doubled),
    )
}

fn st14_operator_and_rock(r: &[ExperimentResult]) -> Option<Finding> {
    let op = Summary::of(digs(r, "st14_operator", "operator")?);
    let alc = Summary::of(digs(r, "st14_operator", "ALC case3")?);
    let (g, l) = (Summary::of(digs(r, "st14_rock", "drift165 granite")?), Summary::of(digs(r, "st14_rock", "drift159 limestone")?));
    let op_ok = op.dig_time_s.mean > alc.dig_time_s.mean
        && op.payload_weighed_kg.mean < alc.payload_weighed_kg.mean
        && op.payload_weighed_kg.sd > alc.payload_weighed_kg.sd;
    finding(
        "ST14: the skilled operator was slower, lighter and more variable than the ALC; denser granite loaded more than limestone",
        op_ok && g.payload_weighed_kg.mean > l.payload_weighed_kg.mean,
        format!(
            "operator td {:.1} s, Md {:.0} +- {:.0} kg; ALC td {:.1} s, Md {:.0} +- {:.0} kg; granite {:.0} kg, limestone {:.0} kg",
            op.dig_time_s.mean,
            op.payload_weighed_kg.mean,
            op.payload_weighed_kg.sd,
            alc.dig_time_s.mean,
            alc.payload_weighed_kg.mean,
            alc.payload_weighed_kg.sd,
            g.payload_weighed_kg.mean,
            l.payload_weighed_kg.mean
        ),
    )
}

/// The findings as a Markdown list.
pub fn findings_markdown(f: &[Finding]) -> String {
    f.iter().map(|f| format!("- **{}**: {}. {}.\n", if f.reproduced { "reproduced" } else { "not yet" }, f.claim, f.evidence)).collect()
}
