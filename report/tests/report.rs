//! The report: its numbers are the harness's for the same seeds, and every figure is
//! written and has something on it.

use std::sync::Arc;

use loader_gym_controllers::{Alc, Summary};
use loader_gym_episode::{EpisodeOptions, run_batch};
use loader_gym_report::{Study, csv, markdown, plant_params, run_study, study, write_report};

fn small() -> Study {
    let mut s = study(4);
    s.experiment.retain(|e| e.id == "r520s_policies" || e.id == "st14_gain");
    s
}

#[test]
fn report_numbers_are_the_harness_numbers_for_the_same_seeds() {
    let st = small();
    let results = run_study(&st, 2, |_| {}).unwrap();
    for r in &results {
        for v in &r.variants {
            let params: Arc<_> = plant_params(&st, &r.experiment, &v.variant, "test").unwrap();
            let opts = EpisodeOptions {
                control_period_s: v.variant.policy.control_period_s,
                time_limit_s: 120.0,
                record_trace: false,
                randomisation: None,
            };
            let seeds: Vec<u64> = (st.seed..st.seed + st.episodes).collect();
            let direct: Vec<_> =
                run_batch(&params, &Alc::new(v.variant.policy.clone()), &seeds, 1, &opts).into_iter().map(|e| e.metrics).collect();
            assert_eq!(v.digs, direct, "{} / {}", r.experiment.id, v.variant.label);
            // The table shows the harness's mean payload.
            let s = Summary::of(&direct);
            if s.payload_weighed_kg.n > 0 {
                let cell = format!("{:.0} ± {:.0}", s.payload_weighed_kg.mean, s.payload_weighed_kg.sd);
                assert!(markdown(r).contains(&cell), "{cell} not in\n{}", markdown(r));
            }
        }
        // One CSV row per dig plus the header.
        assert_eq!(csv(r).lines().count(), 1 + r.variants.len() * st.episodes as usize);
    }
}

fn non_white_fraction(path: &std::path::Path) -> f64 {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb8();
    let n = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
    n as f64 / (img.width() * img.height()) as f64
}

#[test]
fn every_figure_is_written_and_non_trivial() {
    let dir = std::env::temp_dir().join(format!("loader-gym-report-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let md = write_report(&small(), &dir, 2).unwrap();
    assert_eq!(std::fs::read_to_string(dir.join("report.md")).unwrap(), md);
    for id in ["r520s_policies", "st14_gain"] {
        assert!(dir.join(format!("{id}.csv")).exists());
        for kind in ["scatter", "histograms", "traces"] {
            let png = dir.join(format!("{id}_{kind}.png"));
            let f = non_white_fraction(&png);
            assert!(f > 0.02 && f < 0.9, "{}: {f} of pixels drawn", png.display());
            let svg = std::fs::read_to_string(dir.join(format!("{id}_{kind}.svg"))).unwrap();
            assert!(svg.starts_with("<svg") && svg.matches("<text").count() > 10, "{id}_{kind}.svg");
            assert!(md.contains(&format!("{id}_{kind}.png")), "report links {id}_{kind}.png");
        }
    }
}

#[test]
fn an_invalid_study_names_its_field() {
    let mut st = small();
    st.experiment[0].baseline = 7;
    let err = run_study(&st, 1, |_| {}).unwrap_err().to_string();
    assert!(err.contains("experiment[0].baseline") && err.contains("allowed 0 to 2"), "{err}");
    let mut st = small();
    st.experiment[1].variants[0].pile = "gravel".into();
    let err = run_study(&st, 1, |_| {}).unwrap_err().to_string();
    assert!(err.contains("experiment[1].variants[0]") && err.contains("gravel"), "{err}");
}

#[test]
fn the_study_round_trips_through_toml() {
    let st = study(20);
    let text = toml::to_string(&st).unwrap();
    let back: Study = toml::from_str(&text).unwrap();
    assert_eq!(back, st);
}

#[test]
fn the_report_sets_the_fields_r520s_table_beside_the_simulation_and_lists_the_findings() {
    let dir = std::env::temp_dir().join(format!("loader-gym-report-field-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let md = write_report(&small(), &dir, 2).unwrap();
    // The paper's Table 2 figures, and this run's beside them.
    for cell in ["saturated field | saturated sim", "23 (5)", "784 ± 254", "25.7 ± 10.1", "924 ± 85", "4 ("] {
        assert!(md.contains(cell), "{cell} not in the report");
    }
    let sim = loader_gym_report::SimRow::of(&run_study(&small(), 1, |_| {}).unwrap()[0].variants[2].digs);
    assert!(md.contains(&format!("| {} ({}) |", sim.digs, sim.failed)));
    // Findings: each with a verdict, the R520S ones present (the ST14 ones need experiments this run lacks).
    assert!(md.contains("## The field study's findings"));
    let listed = ["- **reproduced**", "- **direction only**", "- **not yet**"]
        .iter()
        .map(|v| md.lines().filter(|l| l.starts_with(v)).count())
        .sum::<usize>();
    let findings = loader_gym_report::findings(&run_study(&small(), 1, |_| {}).unwrap());
    assert_eq!(listed, findings.len());
    assert!(findings.iter().any(|f| f.claim.contains("PI ALC (Case 2) loads more")));
    assert!(findings.iter().all(|f| !f.claim.contains("operator")), "no ST14 operator experiment in this run");
}

#[test]
fn a_studys_physics_step_reaches_every_plant_and_is_checked() {
    let mut st = small();
    let (e, v) = (&st.experiment[0], &st.experiment[0].variants[0]);
    assert_eq!(plant_params(&st, e, v, "test").unwrap().dt_s, 0.002, "unset: the R520S's own step");
    st.physics_step_s = Some(0.004);
    for e in &st.experiment {
        for v in &e.variants {
            assert_eq!(plant_params(&st, e, v, "test").unwrap().dt_s, 0.004, "{} {}", e.id, v.label);
        }
    }
    // The TOML says so, and a study without it reads as unset.
    let text = toml::to_string(&st).unwrap();
    assert!(text.contains("physics_step_s = 0.004"), "{text}");
    assert!(!toml::to_string(&small()).unwrap().contains("physics_step_s"));
    for bad in [0.0, 0.02, f64::NAN] {
        st.physics_step_s = Some(bad);
        let e = run_study(&st, 1, |_| {}).unwrap_err().to_string();
        assert!(e.contains("physics_step_s") && e.contains("allowed 0.0005 to 0.005"), "{e}");
    }
}
