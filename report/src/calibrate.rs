//! Calibration of the reduced pile against a pile with bodies (the rock pile, or the
//! experimental multiscale pile): the same digs (same seeds, same policies) on both,
//! the reduced pile's resistance and fill refitted by grid search so that mean td, Wd
//! and Md agree as closely as the reduced model allows, and a Markdown report with the
//! residual gap, the field's figures beside them, and a force-profile figure.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

use loader_gym_controllers::{Alc, DigMetrics, Phase, Summary, alc_preset, work_unit};
use loader_gym_episode::{Episode, EpisodeOptions, run_batch};
use loader_gym_plant::pile::CoarseSolver;
use loader_gym_plant::{PileModel, Plant, PlantParams};
use plotters::prelude::*;

use crate::field::FIELD_R520S;

/// The field's payloads of the ST14 (the paper's range over its digs) [kg].
const FIELD_ST14_PAYLOAD_KG: (f64, f64) = (13_400.0, 15_600.0);

/// The field's figures for a machine and policy, where the paper gives them: mean td
/// [s] (R520S) and the payload as a range [kg] (R520S: the mean, ST14: the paper's
/// range), with their description.
fn field_figures(machine: &str, policy: &str) -> Option<(Option<f64>, (f64, f64), String)> {
    if let Some(f) = FIELD_R520S.iter().find(|f| machine == "r520s" && f.policy == policy) {
        let text = format!(
            "td {:.1} +- {:.1} s, Md {:.0} +- {:.0} kg ({} successful digs)",
            f.td_ok.0,
            f.td_ok.1,
            f.md_ok.0,
            f.md_ok.1,
            f.digs - f.failed
        );
        return Some((Some(f.td_ok.0), (f.md_ok.0, f.md_ok.0), text));
    }
    (machine == "st14").then(|| {
        let (lo, hi) = FIELD_ST14_PAYLOAD_KG;
        (None, (lo, hi), format!("Md {:.1}-{:.1} t (the paper's range of ST14 payloads; no td given)", lo / 1e3, hi / 1e3))
    })
}

/// A simulated run's gap to the field: td against the field's mean, Md against the
/// field's payload (its mean, or the nearer end of its range; 0 inside it).
fn field_gap(run: &PolicyRun, td: Option<f64>, md: (f64, f64)) -> String {
    let m = means(run);
    let pay = if m[2] < md.0 {
        m[2] / md.0 - 1.0
    } else if m[2] > md.1 {
        m[2] / md.1 - 1.0
    } else {
        0.0
    };
    let time = td.map(|t| format!("td {:+.0} %, ", 100.0 * (m[0] / t - 1.0))).unwrap_or_default();
    format!("{time}Md {:+.0} %", 100.0 * pay)
}

/// The target pile as built for seed 1, in one line.
fn target_facts(base: &PlantParams, model: PileModel) -> String {
    match model {
        PileModel::Multiscale => multiscale_facts(base),
        _ => rock_pile_facts(base),
    }
}

/// What the multiscale pile of `base` is, in a sentence.
fn multiscale_what(base: &PlantParams) -> String {
    let m = &base.multiscale;
    let layer = match m.coarse_solver {
        CoarseSolver::Rapier => "rigid fragments (convex hulls) in rapier3d".to_string(),
        CoarseSolver::Spheres => format!("rigid spheres in the plant's sphere solver (rolling resistance {})", m.sphere_rolling_resistance),
    };
    let sizes = if m.body_size_scale == 1.0 {
        "the field's fragment sizes".to_string()
    } else {
        format!("fragments x{} the field's sizes", m.body_size_scale)
    };
    format!(
        "Multiscale pile (experimental): the fines as a height-field continuum, the coarse layer and the oversize as {layer}, {sizes} \
         (`pile_model = \"multiscale\"`, `coarse_solver = \"{}\"`, `body_size_scale = {}`, the other `MultiscaleParams` their defaults).",
        m.coarse_solver.name(),
        m.body_size_scale
    )
}

fn multiscale_facts(base: &PlantParams) -> String {
    let mut params = base.clone();
    params.pile_model = PileModel::Multiscale;
    let Ok(plant) = Plant::new(params, 1) else { return String::new() };
    let Some(pile) = plant.pile().multiscale() else { return String::new() };
    let b = pile.built();
    format!(
        "Multiscale pile as built (seed 1): {} rigid fragments (the coarse layer and the oversize) on a continuum of {:.3} m cells; \
         height {:.2} m (preset {:.2} m), face {:.1} deg (preset {:.1} deg), bulk density {:.0} kg/m^3 (preset {:.0} kg/m^3).",
        pile.fragment_count(),
        pile.continuum().cell_m(),
        b.height_m,
        base.pile.height_m,
        b.face_slope.atan().to_degrees(),
        base.pile.face_angle_rad.to_degrees(),
        b.bulk_density_kg_m3,
        base.pile.nominal_bulk_density()
    )
}

/// One line on the rock pile as built for seed 1 (the report's first dig).
fn rock_pile_facts(base: &PlantParams) -> String {
    let mut params = base.clone();
    params.pile_model = PileModel::Rocks;
    let r = &params.rocks;
    let Ok(plant) = Plant::new(params.clone(), 1) else { return String::new() };
    let Some(pile) = plant.pile().rocks() else { return String::new() };
    let (l, c) = (base.machine.bucket.width_m, pile.coarse_grain());
    let core = pile.core_porosity();
    format!(
        "Rock pile as built (seed 1): {} fragments, sizes scaled x{c:.2} from the pile's {:.3} +- {:.3} m (coarse-graining aims at {} fragments); \
         {:.1} m wide between walls ({:.2} bucket widths of clearance a side), flat top {:.1} m; settled height {:.2} m (preset {:.2} m), \
         face {:.1} deg (preset {:.1} deg), porosity {:.2} in its core and {:.2} under its surface (preset {:.2}); physics step {} ms, {} solver substeps, fragments beyond {} m frozen.",
        pile.fragment_count(),
        base.pile.fragment_size_m,
        base.pile.fragment_size_sd_m,
        r.max_fragments,
        l * (1.0 + 2.0 * r.side_clearance_widths),
        r.side_clearance_widths,
        r.top_length_widths * l,
        pile.height_m(),
        base.pile.height_m,
        pile.face_angle_rad().to_degrees(),
        base.pile.face_angle_rad.to_degrees(),
        core,
        pile.porosity(),
        base.pile.porosity,
        r.physics_dt_s * 1e3,
        r.substeps,
        r.freeze_beyond_m
    )
}

/// Multipliers of the reduced pile's penetration and curl factors searched [-].
pub const RESISTANCE_GRID: [f64; 8] = [0.15, 0.2, 0.3, 0.4, 0.55, 0.75, 1.0, 1.3];
/// Fill efficiencies searched [-].
pub const FILL_GRID: [f64; 8] = [0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.65, 0.8];

/// One policy's digs on one pile.
#[derive(Debug, Clone)]
pub struct PolicyRun {
    /// Policy preset.
    pub policy: String,
    /// Digs in seed order.
    pub episodes: Vec<Episode>,
}

/// The calibration of one machine and pile.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// Machine preset.
    pub machine: String,
    /// Pile preset.
    pub pile: String,
    /// Seeds of the digs.
    pub seeds: Vec<u64>,
    /// The pile calibrated against (`Rocks` or `Multiscale`).
    pub target_model: PileModel,
    /// Its digs per policy.
    pub target: Vec<PolicyRun>,
    /// Reduced pile, preset parameters.
    pub reduced: Vec<PolicyRun>,
    /// Reduced pile, refitted parameters.
    pub refitted: Vec<PolicyRun>,
    /// Best resistance multiplier and fill efficiency.
    pub fit: (f64, f64),
    /// Objective at the fit (sum of squared relative errors of mean td, Wd, Md).
    pub objective: f64,
}

fn runs(params: &Arc<PlantParams>, policies: &[&str], seeds: &[u64], threads: usize, trace: bool) -> Vec<PolicyRun> {
    policies
        .iter()
        .map(|name| {
            let p = alc_preset(&params.machine, name).expect("policy preset exists for the machine");
            let opts =
                EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 90.0, record_trace: trace, randomisation: None };
            PolicyRun { policy: name.to_string(), episodes: run_batch(params, &Alc::new(p), seeds, threads, &opts) }
        })
        .collect()
}

fn means(run: &PolicyRun) -> [f64; 3] {
    let s = Summary::of(&run.episodes.iter().map(|e| e.metrics.clone()).collect::<Vec<DigMetrics>>());
    [s.dig_time_s.mean, s.dig_work.mean, s.payload_weighed_kg.mean]
}

fn objective(target: &[PolicyRun], candidate: &[PolicyRun]) -> f64 {
    target.iter().zip(candidate).map(|(t, c)| means(t).iter().zip(means(c)).map(|(a, b)| ((b - a) / a).powi(2)).sum::<f64>()).sum()
}

fn with(base: &PlantParams, resistance: f64, fill: f64) -> Arc<PlantParams> {
    let mut p = base.clone();
    p.pile_model = PileModel::Reduced;
    p.pile.penetration_factor *= resistance;
    p.pile.curl_factor *= resistance;
    p.pile.fill_efficiency = fill;
    Arc::new(p)
}

/// Runs the calibration of the reduced pile against `target_model` (`Rocks` or
/// `Multiscale`) for `base` with `policies`.
pub fn calibrate(base: &PlantParams, target_model: PileModel, policies: &[&str], seeds: &[u64], threads: usize) -> Calibration {
    let mut target = base.clone();
    target.pile_model = target_model;
    let target = runs(&Arc::new(target), policies, seeds, threads, true);
    let reduced = runs(&with(base, 1.0, base.pile.fill_efficiency), policies, seeds, threads, true);
    let mut best = (f64::INFINITY, 1.0, base.pile.fill_efficiency);
    for &k in &RESISTANCE_GRID {
        for &f in &FILL_GRID {
            let o = objective(&target, &runs(&with(base, k, f), policies, seeds, threads, false));
            if o < best.0 {
                best = (o, k, f);
            }
        }
    }
    let refitted = runs(&with(base, best.1, best.2), policies, seeds, threads, true);
    Calibration {
        machine: base.machine.name.clone(),
        pile: base.pile.name.clone(),
        seeds: seeds.to_vec(),
        target_model,
        target,
        reduced,
        refitted,
        fit: (best.1, best.2),
        objective: best.0,
    }
}

/// The report's file stem: `<machine>` against the rock pile, `<machine>_multiscale`
/// against the multiscale pile with its default coarse layer, `_spheres` after that
/// for the sphere layer and `_x<scale>` for fragments scaled from the field's sizes.
pub fn calibration_stem(c: &Calibration, base: &PlantParams) -> String {
    match c.target_model {
        PileModel::Multiscale => {
            let mut stem = format!("{}_multiscale", c.machine);
            if base.multiscale.coarse_solver == CoarseSolver::Spheres {
                stem.push_str("_spheres");
            }
            if base.multiscale.body_size_scale != 1.0 {
                stem.push_str(&format!("_x{}", base.multiscale.body_size_scale));
            }
            stem
        }
        _ => c.machine.clone(),
    }
}

/// Writes `<stem>.md` and `<stem>_force.png` into `dir` (`calibration_stem`); returns
/// the Markdown.
pub fn write_calibration(c: &Calibration, base: &PlantParams, dir: &Path) -> Result<String, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
    let (wu, wname) = work_unit(base.machine.sensors.force_scale);
    let (name, label, what) = match c.target_model {
        PileModel::Multiscale => ("multiscale pile", "multiscale", multiscale_what(base)),
        _ => (
            "rock pile",
            "rocks",
            "Rock pile: rigid convex-hull fragments in rapier3d (`pile_model = \"rocks\"`, the machine's default `RockParams`)."
                .to_string(),
        ),
    };
    let mut md = String::new();
    let _ = writeln!(md, "# Reduced pile vs {name}: {} on {}\n", c.machine, c.pile);
    let _ = writeln!(
        md,
        "Same seeds ({} digs per policy: seeds {}..={}), same policies, same machine. {what} Refit: grid search over a multiplier on the reduced pile's \
         penetration and curl factors ({:?}) and its fill efficiency ({:?}), minimising the sum over policies of squared relative errors of mean td, Wd and Md.\n",
        c.seeds.len(),
        c.seeds.first().unwrap_or(&0),
        c.seeds.last().unwrap_or(&0),
        RESISTANCE_GRID,
        FILL_GRID
    );
    let _ = writeln!(md, "{}\n", target_facts(base, c.target_model));
    let _ = writeln!(
        md,
        "Best fit: resistance x{:.2} (penetration factor {:.2} -> {:.2}, curl factor {:.2} -> {:.2}), fill efficiency {:.2} -> {:.2}; objective {:.3}.\n",
        c.fit.0,
        base.pile.penetration_factor,
        base.pile.penetration_factor * c.fit.0,
        base.pile.curl_factor,
        base.pile.curl_factor * c.fit.0,
        base.pile.fill_efficiency,
        c.fit.1,
        c.objective
    );
    let _ = writeln!(
        md,
        "| policy | pile | success | td s | Wd {wname} | Md kg | (Md - true) / true (mean abs) | gap to {label} td / Wd / Md |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    for (i, r) in c.target.iter().enumerate() {
        let target = means(r);
        for (row, run) in [(label, r), ("reduced (preset)", &c.reduced[i]), ("reduced (refitted)", &c.refitted[i])] {
            let ms: Vec<DigMetrics> = run.episodes.iter().map(|e| e.metrics.clone()).collect();
            let s = Summary::of(&ms);
            let m = means(run);
            let weigh: Vec<f64> =
                ms.iter().filter_map(|d| Some((d.payload_weighed_kg? - d.payload_true_kg).abs() / d.payload_true_kg.max(1.0))).collect();
            let weigh_err = weigh.iter().sum::<f64>() / weigh.len().max(1) as f64;
            let gap = if row == label {
                "-".to_string()
            } else {
                format!(
                    "{:+.0} % / {:+.0} % / {:+.0} %",
                    100.0 * (m[0] / target[0] - 1.0),
                    100.0 * (m[1] / target[1] - 1.0),
                    100.0 * (m[2] / target[2] - 1.0)
                )
            };
            let _ = writeln!(
                md,
                "| {} | {row} | {:.0} % | {:.2} +- {:.2} | {:.3} +- {:.3} | {:.0} +- {:.0} | {:.1} % | {gap} |",
                r.policy,
                100.0 * s.success_rate,
                s.dig_time_s.mean,
                s.dig_time_s.sd,
                s.dig_work.mean / wu,
                s.dig_work.sd / wu,
                s.payload_weighed_kg.mean,
                s.payload_weighed_kg.sd,
                100.0 * weigh_err
            );
        }
    }
    let _ = writeln!(md, "\nThe field, for the same machine and policy (the paper's figures), and each pile's gap to it:\n");
    for (i, r) in c.target.iter().enumerate() {
        match field_figures(&c.machine, &r.policy) {
            Some((td, pay, text)) => {
                let _ = writeln!(
                    md,
                    "- {}: {text}; {label} {}; reduced (preset) {}; reduced (refitted) {}",
                    r.policy,
                    field_gap(r, td, pay),
                    field_gap(&c.reduced[i], td, pay),
                    field_gap(&c.refitted[i], td, pay)
                );
            }
            None => {
                let _ = writeln!(md, "- {}: not in the paper", r.policy);
            }
        }
    }
    let stem = calibration_stem(c, base);
    let png = dir.join(format!("{stem}_force.png"));
    force_figure(c, label, &png)?;
    let _ = writeln!(
        md,
        "\n![sensed boom force from entry, first seed]({stem}_force.png)\n\nSensed boom force (the ALC's fS) against time from entry for the first seed, each policy, on the {name} and on the reduced pile before and after the refit."
    );
    std::fs::write(dir.join(format!("{stem}.md")), &md).map_err(|e| format!("writing: {e}"))?;
    Ok(md)
}

/// A labelled, coloured line of (time, force) points.
type Series<'a> = (&'a str, RGBColor, Vec<(f64, f64)>);

fn force_figure(c: &Calibration, label: &str, png: &Path) -> Result<(), String> {
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    let root = BitMapBackend::new(png, (1000, 360 * c.target.len() as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| format!("{e:?}"))?;
    let areas = root.split_evenly((c.target.len(), 1));
    for (i, area) in areas.iter().enumerate() {
        let series: Vec<Series> =
            [(label, RED, &c.target[i]), ("reduced (preset)", BLUE, &c.reduced[i]), ("reduced (refitted)", GREEN, &c.refitted[i])]
                .into_iter()
                .map(|(l, col, run)| (l, col, profile(&run.episodes[0])))
                .collect();
        let tmax = series.iter().flat_map(|s| s.2.iter().map(|p| p.0)).fold(1.0, f64::max);
        let (fmin, fmax) =
            series.iter().flat_map(|s| s.2.iter().map(|p| p.1)).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{} on {}: {}", c.machine, c.pile, c.target[i].policy), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..tmax, fmin.min(0.0)..fmax.max(1.0) * 1.05)
            .map_err(|e| format!("{e:?}"))?;
        chart
            .configure_mesh()
            .x_desc("time from entry [s]")
            .y_desc("sensed boom force [sensor units, N]")
            .draw()
            .map_err(|e| format!("{e:?}"))?;
        for (label, col, pts) in series {
            chart
                .draw_series(LineSeries::new(pts, col.stroke_width(2)))
                .map_err(|e| format!("{e:?}"))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
        }
        chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(|e| format!("{e:?}"))?;
    }
    root.present().map_err(|e| format!("{e:?}"))
}

/// (time from entry, sensed boom force) over the dig, to breakout.
fn profile(e: &Episode) -> Vec<(f64, f64)> {
    let start = e.trace.iter().find(|r| r.phase == Phase::Dig).map(|r| r.time_s).unwrap_or(0.0);
    e.trace.iter().filter(|r| matches!(r.phase, Phase::Dig | Phase::StuckWait)).map(|r| (r.time_s - start, r.readings.boom_force)).collect()
}
