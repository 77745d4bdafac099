//! The field study's findings, each checked on the report's own digs with the field's
//! magnitude beside ours and the tolerance that decides it. A finding is
//! **reproduced** when direction and magnitude both hold, **direction only** when the
//! simulation moves the right way by the wrong amount (a different mechanism may be
//! at work), **not yet** when it does not move the right way. Where the field gives
//! no magnitude the finding says so and its direction decides. A finding whose
//! experiment is not in the run (`--only`) is left out.

use loader_gym_controllers::{Cause, DigMetrics, Outcome, Summary};

use crate::field::FIELD_R520S;
use crate::run::ExperimentResult;

/// How far the simulation shows a finding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The right direction, within the tolerance of the field's magnitude.
    Reproduced,
    /// The right direction, outside the tolerance.
    DirectionOnly,
    /// Not the right direction.
    NotYet,
}

impl Verdict {
    /// The verdict of a direction and a magnitude check.
    pub fn of(direction: bool, magnitude: bool) -> Verdict {
        match (direction, magnitude) {
            (true, true) => Verdict::Reproduced,
            (true, false) => Verdict::DirectionOnly,
            _ => Verdict::NotYet,
        }
    }

    /// As the report prints it.
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::DirectionOnly => "direction only",
            Verdict::NotYet => "not yet",
        }
    }
}

/// One finding and what the simulation shows of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// What the field study reports.
    pub claim: &'static str,
    /// How far the simulation shows it.
    pub verdict: Verdict,
    /// The field's magnitude and the tolerance the simulation's is held to.
    pub field: &'static str,
    /// The simulation's numbers behind the verdict.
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

fn finding(claim: &'static str, field: &'static str, (direction, magnitude): (bool, bool), evidence: String) -> Option<Finding> {
    Some(Finding { claim, verdict: Verdict::of(direction, magnitude), field, evidence })
}

/// True when `x` is within `tol` (relative) of `target`.
fn near(x: f64, target: f64, tol: f64) -> bool {
    (x - target).abs() <= tol * target.abs()
}

fn failures(d: &[DigMetrics]) -> usize {
    d.iter().filter(|m| !m.success()).count()
}

/// A finding's check: `None` when the run lacks its experiments.
type Check = fn(&[ExperimentResult]) -> Option<Finding>;

/// Every finding the run's experiments can speak to.
pub fn findings(results: &[ExperimentResult]) -> Vec<Finding> {
    let checks: [Check; 16] = [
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
        st14_operator,
        st14_expert,
        st14_rock,
    ];
    checks.iter().filter_map(|c| c(results)).collect()
}

fn every_policy_fails(r: &[ExperimentResult]) -> Option<Finding> {
    let d: Vec<(&str, &[DigMetrics])> =
        ["saturated", "case1", "case2"].iter().map(|p| Some((*p, digs(r, "r520s_policies", p)?))).collect::<Option<_>>()?;
    let rate = |d: &[DigMetrics]| failures(d) as f64 / d.len().max(1) as f64;
    let direction = d.iter().all(|(_, d)| failures(d) > 0 && failures(d) * 3 < d.len());
    // The field's rates, saturated 5 of 23, Case 1 2 of 21, Case 2 2 of 13.
    let magnitude = d.iter().zip(FIELD_R520S.iter()).all(|((_, d), f)| (rate(d) - f.failed as f64 / f.digs as f64).abs() <= 0.15);
    let ev = d.iter().map(|(p, d)| format!("{p} {} of {}", failures(d), d.len())).collect::<Vec<_>>().join(", ");
    finding(
        "R520S: every policy fails now and then, in fewer than a third of its digs",
        "field: saturated 5 of 23 (22 %), Case 1 2 of 21 (10 %), Case 2 2 of 13 (15 %); each rate within 15 points",
        (direction, magnitude),
        format!("failed: {ev}"),
    )
}

fn entry_failures_are_floor_or_spill(r: &[ExperimentResult]) -> Option<Finding> {
    r.iter().find(|e| e.experiment.id == "r520s_policies" || e.experiment.id == "st14_operator")?;
    let all: Vec<&DigMetrics> = r.iter().flat_map(|e| e.variants.iter().flat_map(|v| v.digs.iter())).collect();
    let failed = all.iter().filter(|d| !d.success()).count();
    let entry: Vec<&&DigMetrics> = all.iter().filter(|d| d.outcome_label().starts_with("entry force never reached")).collect();
    let physical = entry.iter().filter(|d| matches!(d.cause, Some(Cause::FloorStrike | Cause::Spillage))).count();
    finding(
        "Both machines: failed digs never crossed the entry force, the bucket striking the floor (unloading the front axle) or riding on spill",
        "field: every failed dig failed at entry; at least 80 % of the failures at entry, most of those by floor or spill",
        (!entry.is_empty() && physical * 2 > entry.len(), entry.len() as f64 >= 0.8 * failed as f64),
        format!("{} failures in the run, {} at entry, {physical} of those by floor strike or spillage", failed, entry.len()),
    )
}

fn saturated_spreads(r: &[ExperimentResult]) -> Option<Finding> {
    let sat = Summary::of(digs(r, "r520s_policies", "saturated")?).payload_weighed_kg;
    let pi = Summary::of(digs(r, "r520s_policies", "case2")?).payload_weighed_kg;
    let (f_sat, f_pi) = (FIELD_R520S[0].md_ok.1, FIELD_R520S[2].md_ok.1);
    finding(
        "R520S: saturated digging's payload is widely spread, the PI's tight",
        "field: sd 254 kg saturated, 85 kg PI (3.0x); each within 35 %",
        (sat.sd > 1.5 * pi.sd, near(sat.sd, f_sat, 0.35) && near(pi.sd, f_pi, 0.35)),
        format!("payload sd: saturated {:.0} kg, PI {:.0} kg ({:.1}x)", sat.sd, pi.sd, sat.sd / pi.sd),
    )
}

fn pi_loads_more(r: &[ExperimentResult]) -> Option<Finding> {
    let sat = Summary::of(digs(r, "r520s_policies", "saturated")?).payload_weighed_kg;
    let pi = Summary::of(digs(r, "r520s_policies", "case2")?).payload_weighed_kg;
    let field = FIELD_R520S[2].md_ok.0 / FIELD_R520S[0].md_ok.0;
    finding(
        "R520S: the PI ALC (Case 2) loads more than saturated digging",
        "field: 924 vs 784 kg (+18 %); the ratio within 8 points",
        (pi.mean > sat.mean, (pi.mean / sat.mean - field).abs() <= 0.08),
        format!("Md: PI {:.0} kg, saturated {:.0} kg ({:+.0} %)", pi.mean, sat.mean, 100.0 * (pi.mean / sat.mean - 1.0)),
    )
}

fn case1_slow(r: &[ExperimentResult]) -> Option<Finding> {
    let c1 = Summary::of(digs(r, "r520s_policies", "case1")?).dig_time_s;
    let sat = Summary::of(digs(r, "r520s_policies", "saturated")?).dig_time_s;
    finding(
        "R520S: Case 1 (one-sided P) is slow, its stalls recovered by stuck handling",
        "field: td 25.7 s, saturated 6.2 s; Case 1's within 30 %",
        (c1.mean >= 2.0 * sat.mean, near(c1.mean, FIELD_R520S[1].td_ok.0, 0.3)),
        format!("td: Case 1 {:.1} s, saturated {:.1} s", c1.mean, sat.mean),
    )
}

fn saturated_long_tail(r: &[ExperimentResult]) -> Option<Finding> {
    let d = digs(r, "r520s_policies", "saturated")?;
    let sat = Summary::of(d).dig_time_s;
    let ok: Vec<f64> = d.iter().filter_map(|m| m.dig_time_s).collect();
    let long = ok.iter().filter(|&&t| t > 3.0).count() as f64 / ok.len().max(1) as f64;
    finding(
        "R520S: saturated digging's dig time has a long tail",
        "field: td 6.2 +- 12.6 s (sd twice the mean); at least 10 % of the digs over 3 s and the sd at least the mean",
        (sat.sd > 0.5 * sat.mean, long >= 0.1 && sat.sd >= sat.mean),
        format!("td {:.2} +- {:.2} s, {:.0} % of the digs over 3 s", sat.mean, sat.sd, 100.0 * long),
    )
}

fn case1_gain(r: &[ExperimentResult]) -> Option<Finding> {
    let s = labels(r, "r520s_case1_gain")?;
    let sat: Vec<f64> = s.iter().map(|(_, s)| s.saturation_fraction.mean).collect();
    let direction = sat.windows(2).all(|w| w[0] > w[1]);
    let magnitude = sat.len() == 3 && sat[0] >= 0.9 && (0.5..0.9).contains(&sat[1]) && sat[2] < 0.1;
    finding(
        "R520S: Case 1's valve saturates at kp 1e-5, mostly at 5e-6, and uses the range between deadband and full at 1e-6",
        "field: saturated all dig, mostly, not at all; read as at least 90 %, 50-90 %, under 10 %",
        (direction, magnitude),
        format!(
            "saturation {}",
            s.iter().map(|(l, s)| format!("{l}: {:.0} %", 100.0 * s.saturation_fraction.mean)).collect::<Vec<_>>().join(", ")
        ),
    )
}

fn case1_target(r: &[ExperimentResult]) -> Option<Finding> {
    let s = labels(r, "r520s_case1_target")?;
    let (hi, lo) = (s.first()?.1.dig_time_s.mean, s.last()?.1.dig_time_s.mean);
    finding(
        "R520S: lowering Case 1's target from 88 to 80 kN curls earlier",
        "field: no magnitude given; the direction decides",
        (lo < hi, true),
        format!("td {hi:.1} s at 88 kN, {lo:.1} s at 80 kN"),
    )
}

fn case2_ki(r: &[ExperimentResult]) -> Option<Finding> {
    let s = labels(r, "r520s_case2_ki")?;
    let td: Vec<f64> = s.iter().map(|(_, s)| s.dig_time_s.mean).collect();
    let spread = td.iter().cloned().fold(f64::MIN, f64::max) - td.iter().cloned().fold(f64::MAX, f64::min);
    finding(
        "R520S: Case 2's integral gain matters (too low: fS hovers at fT and the dig stalls)",
        "field: no magnitude given; td changing by over 10 % across the sweep decides",
        (spread > 0.1 * td[0], true),
        format!("td over ki 1e-7..1.2e-7: {td:.2?} s"),
    )
}

fn brake(r: &[ExperimentResult]) -> Option<Finding> {
    let s = labels(r, "r520s_brake")?;
    let at = |l: &str| s.iter().find(|(x, _)| x.starts_with(l)).map(|(_, s)| s.clone());
    let (half, none) = (at("brake 50 %")?, at("brake 0 %")?);
    finding(
        "R520S: too little brake and the thrust stalls the dig (fS past the actuators' lifting capacity)",
        "field: no magnitude given; the direction decides",
        (none.success_rate < half.success_rate, true),
        format!("success {:.0} % without brake, {:.0} % at 50 %", 100.0 * none.success_rate, 100.0 * half.success_rate),
    )
}

fn brake_peak(r: &[ExperimentResult]) -> Option<Finding> {
    let e = r.iter().find(|e| e.experiment.id == "r520s_brake")?;
    let median_peak = |label: &str| {
        let v = e.variants.iter().find(|v| v.variant.label.starts_with(label))?;
        let mut peaks: Vec<f64> = v.digs.iter().filter(|d| d.digging_s > 0.0).map(|d| d.peak_boom_force).collect();
        peaks.sort_by(f64::total_cmp);
        peaks.get(peaks.len() / 2).copied()
    };
    let (half, none) = (median_peak("brake 50 %")?, median_peak("brake 0 %")?);
    finding(
        "R520S: about 50 % brake keeps the peak reaction force under 100 kN",
        "field: peak under 100 kN at 50 % brake; the median peak under 100 kN",
        (half < none, half < 100e3),
        format!("median peak fS {:.0} kN at 50 % brake, {:.0} kN without", half / 1e3, none / 1e3),
    )
}

fn st14_target(r: &[ExperimentResult]) -> Option<Finding> {
    let e = r.iter().find(|e| e.experiment.id == "st14_target")?;
    let s = labels(r, "st14_target")?;
    let td: Vec<f64> = s.iter().map(|(_, s)| s.dig_time_s.mean).collect();
    let sat: Vec<f64> = s.iter().map(|(_, s)| s.saturation_fraction.mean).collect();
    let lowest = &e.variants.last()?.digs;
    // A stall is the admittance error driven to zero, not a timeout.
    let law_stalls = lowest.iter().filter(|d| d.cause == Some(Cause::LawStall)).count();
    let timeouts = lowest.iter().filter(|d| d.cause == Some(Cause::Timeout) || d.outcome == Outcome::TimeLimit).count();
    let held = lowest.iter().filter(|d| d.cause == Some(Cause::Held)).count();
    let longer = td.windows(2).take(s.len() - 2).all(|w| w[0] < w[1]);
    let less_sat = sat.windows(2).all(|w| w[0] >= w[1]);
    finding(
        "ST14: lowering fT lengthens the dig and lowers valve saturation; at the lowest targets the dig stalls (error driven to zero) and fails",
        "field: no magnitudes given; at the lowest target at least half the digs fail by the error driven to zero, not by a timeout",
        (longer && less_sat, law_stalls * 2 >= lowest.len()),
        format!(
            "{}; lowest target: {law_stalls} of {} stalled with the error near zero, {held} held below the relief under the law's demand, {timeouts} timed out",
            s.iter()
                .map(|(l, s)| format!(
                    "{l}: td {:.1} s, {:.0} % saturated, {:.0} % ok",
                    s.dig_time_s.mean,
                    100.0 * s.saturation_fraction.mean,
                    100.0 * s.success_rate
                ))
                .collect::<Vec<_>>()
                .join("; "),
            lowest.len()
        ),
    )
}

fn st14_gain(r: &[ExperimentResult]) -> Option<Finding> {
    let s = labels(r, "st14_gain")?;
    let (base, doubled) = (s.first()?.1.saturation_fraction.mean, s.last()?.1.saturation_fraction.mean);
    finding(
        "ST14: doubling kA from 0.001 to 0.002 saturates the valve almost always",
        "field: almost always saturated at 0.002; read as at least 90 % of the dig",
        (doubled > base + 0.3, doubled >= 0.9),
        format!("saturation {:.0} % -> {:.0} %", 100.0 * base, 100.0 * doubled),
    )
}

fn st14_operator(r: &[ExperimentResult]) -> Option<Finding> {
    operator_against_alc(r, "operator", "ST14: the skilled operator was slower, lighter and more variable than the ALC")
}

fn st14_expert(r: &[ExperimentResult]) -> Option<Finding> {
    operator_against_alc(
        r,
        "expert",
        "ST14: the skilled operator was slower, lighter and more variable than the ALC (the expert of the literature: pumps by feel, lifts for traction, breaks out by judgement, no offset from the ALC)",
    )
}

/// The field's operator finding for the operator model `variant` of the ST14's
/// operator experiment, against its ALC.
fn operator_against_alc(r: &[ExperimentResult], variant: &str, claim: &'static str) -> Option<Finding> {
    let op = Summary::of(digs(r, "st14_operator", variant)?);
    let alc = Summary::of(digs(r, "st14_operator", "ALC case3")?);
    let (om, am) = (op.payload_weighed_kg, alc.payload_weighed_kg);
    let direction = op.dig_time_s.mean > alc.dig_time_s.mean && om.mean < am.mean && om.sd > am.sd;
    finding(
        claim,
        "field: the operator's payload clearly lower and more spread; read as at least 5 % lighter with an sd at least 1.5x the ALC's",
        (direction, om.mean <= 0.95 * am.mean && om.sd >= 1.5 * am.sd),
        format!(
            "{variant} td {:.1} s, Md {:.0} +- {:.0} kg; ALC td {:.1} s, Md {:.0} +- {:.0} kg",
            op.dig_time_s.mean, om.mean, om.sd, alc.dig_time_s.mean, am.mean, am.sd
        ),
    )
}

fn st14_rock(r: &[ExperimentResult]) -> Option<Finding> {
    let (g, l) = (Summary::of(digs(r, "st14_rock", "drift165 granite")?), Summary::of(digs(r, "st14_rock", "drift159 limestone")?));
    let (g, l) = (g.payload_weighed_kg.mean, l.payload_weighed_kg.mean);
    finding(
        "ST14: denser granite loaded more than limestone; rock type barely changed the force profiles",
        "field: no magnitude given; the direction decides",
        (g > l, true),
        format!("granite {g:.0} kg, limestone {l:.0} kg"),
    )
}

/// The findings as a Markdown list.
pub fn findings_markdown(f: &[Finding]) -> String {
    f.iter().map(|f| format!("- **{}**: {}. {}. Simulation: {}.\n", f.verdict.label(), f.claim, f.field, f.evidence)).collect()
}
