//! The comparison: the ALC against itself shows no difference under either protocol,
//! saturated digging on the R520S is found lighter than Case 2 at 95 % and, under
//! protocol v2, less productive over the cycle, the same seeds give the same report
//! byte for byte, and the digs CSV round-trips (with errors naming the line), in
//! either protocol's columns.

use std::sync::Arc;

use loader_gym_controllers::{Alc, alc_preset, work_unit};
use loader_gym_episode::{EpisodeOptions, StudySetup, run_batch, run_episode};
use loader_gym_plant::{PileModel, PlantParams};
use loader_gym_report::compare::protocol::{Protocol, evaluation_seeds};
use loader_gym_report::compare::{Context, Dig, Side, TracePoint, compare, digs_csv, read_sides, write_comparison};

fn r520s() -> Arc<PlantParams> {
    Arc::new(StudySetup::named("r520s").unwrap().plant_params(PileModel::Reduced))
}

fn v2(p: &PlantParams) -> Protocol {
    Protocol::of(2, &p.machine, &p.pile, None).unwrap()
}

fn side(params: &Arc<PlantParams>, policy: &str, seeds: &[u64]) -> Side {
    let alc = Alc::new(alc_preset(&params.machine, policy).unwrap());
    let opts =
        EpisodeOptions { control_period_s: alc.params().control_period_s, time_limit_s: 60.0, record_trace: false, randomisation: None };
    let digs: Vec<Dig> = run_batch(params, &alc, seeds, 2, &opts).iter().map(|e| Dig::from(&e.metrics)).collect();
    let mut s = Side { label: policy.into(), digs, traces: vec![] };
    let seed = s.median_seed().unwrap();
    let trace = run_episode(params, &alc, seed, &EpisodeOptions { record_trace: true, ..opts }).trace;
    s.traces.push((seed, trace.iter().map(TracePoint::from).collect()));
    s
}

#[test]
fn the_alc_against_itself_differs_in_nothing() {
    let p = r520s();
    let seeds = evaluation_seeds(40);
    let a = side(&p, "case2", &seeds);
    let b = Side { label: "case2 again".into(), ..side(&p, "case2", &seeds) };
    for protocol in [Protocol::V1, v2(&p)] {
        for row in compare(&a, &b, work_unit(1.0), &protocol) {
            assert!(row.diff.lo <= 0.0 && 0.0 <= row.diff.hi, "{}: {:?}", row.key, row.diff);
            assert_eq!(row.verdict("case2", "case2 again"), "no difference at 95 %", "{}", row.key);
        }
    }
}

#[test]
fn saturated_digging_is_found_lighter_than_case2_at_95_percent() {
    let p = r520s();
    let seeds = evaluation_seeds(40);
    let (case2, saturated) = (side(&p, "case2", &seeds), side(&p, "saturated", &seeds));
    let rows = compare(&saturated, &case2, work_unit(1.0), &Protocol::V1);
    let get = |k: &str| rows.iter().find(|r| r.key == k).unwrap();
    let payload = get("payload_all");
    assert!(payload.diff.hi < 0.0, "saturated minus case2: {:?}", payload.diff);
    assert_eq!(payload.verdict("saturated", "case2"), "case2 better (higher)");
    assert!(get("payload_weighed").diff.hi < 0.0);
    // And it is faster, as in the field.
    assert_eq!(get("dig_time").verdict("saturated", "case2"), "saturated better (lower)");
    // The interval is a real interval: each side's own interval holds its estimate.
    for r in &rows {
        assert!(r.a.lo <= r.a.value && r.a.value <= r.a.hi, "{}: {:?}", r.key, r.a);
    }
}

#[test]
fn over_the_cycle_case2_is_more_productive_than_saturated_digging() {
    // The field's verdict, which protocol v1's payload per second of dig reverses.
    let p = r520s();
    let seeds = evaluation_seeds(40);
    let (case2, saturated) = (side(&p, "case2", &seeds), side(&p, "saturated", &seeds));
    let rows = compare(&case2, &saturated, work_unit(1.0), &v2(&p));
    let get = |k: &str| rows.iter().find(|r| r.key == k).unwrap();
    let productivity = get("productivity");
    assert_eq!(rows[0].key, "productivity", "the headline comes first");
    assert!(productivity.diff.lo > 0.0, "case2 minus saturated [t/h]: {:?}", productivity.diff);
    assert_eq!(productivity.verdict("case2", "saturated"), "case2 better (higher)");
    assert!(productivity.name.contains("30 s cycle"), "{}", productivity.name);
    let v1 = compare(&case2, &saturated, work_unit(1.0), &Protocol::V1);
    let score = v1.iter().find(|r| r.key == "score").unwrap();
    assert_eq!(score.verdict("case2", "saturated"), "saturated better (higher)", "v1 ranks fast light digging first");
    // Success: score intervals, each side's holding its rate.
    let s = get("success");
    assert!(s.a.lo <= s.a.value && s.a.value <= s.a.hi && s.a.hi <= 100.0, "{:?}", s.a);
    // The spread and the fill factor, where the field judged the PI: tighter, fuller.
    assert_eq!(get("payload_cv").verdict("case2", "saturated"), "case2 better (lower)");
    let fill = get("fill_factor");
    assert!(fill.a.value > fill.b.value && fill.a.value > 0.8 && fill.a.value < 1.3, "{:?}", fill.a);
    // The simulator's physical work and wheel slip are reported.
    assert!(get("work_per_tonne_true").a.value.is_finite() && get("wheel_slip").a.value.is_finite());
}

#[test]
fn a_metric_with_no_pairs_says_so_rather_than_no_difference() {
    // Side a never succeeds: td, Wd and Md (over seeds where both succeeded) have no
    // pairs; success still compares.
    let dig = |seed, success| Dig {
        seed,
        success,
        outcome: if success { "success".into() } else { "entry force never reached".into() },
        dig_time_s: success.then_some(5.0 + seed as f64 % 3.0),
        digging_s: if success { 5.0 + seed as f64 % 3.0 } else { 0.0 },
        dig_work: success.then_some(2e4),
        payload_weighed_kg: success.then_some(800.0 + seed as f64 % 7.0),
        payload_true_kg: if success { 810.0 } else { 0.0 },
        saturation_fraction: 0.0,
        dig_work_true_j: success.then_some(1e4),
        wheel_slip_fraction: success.then_some(0.0),
    };
    let seeds = evaluation_seeds(12);
    let a = Side { label: "never".into(), digs: seeds.iter().map(|&s| dig(s, false)).collect(), traces: vec![] };
    let b = Side { label: "always".into(), digs: seeds.iter().map(|&s| dig(s, true)).collect(), traces: vec![] };
    let p = r520s();
    let rows = compare(&a, &b, work_unit(1.0), &v2(&p));
    let get = |k: &str| rows.iter().find(|r| r.key == k).unwrap();
    for k in ["dig_time", "dig_work", "payload_weighed"] {
        assert_eq!(get(k).n, 0);
        assert_eq!(get(k).verdict("never", "always"), "no pairs", "{k}");
    }
    assert_eq!(get("success").verdict("never", "always"), "always better (higher)");
    assert_eq!(get("productivity").verdict("never", "always"), "always better (higher)");
}

#[test]
fn the_same_seeds_write_the_same_report_byte_for_byte() {
    let p = r520s();
    let seeds = evaluation_seeds(12);
    let ctx = Context { subject: "R520S".into(), work_unit: work_unit(1.0), protocol: v2(&p) };
    let base = std::env::temp_dir().join(format!("loader-gym-compare-{}", std::process::id()));
    let mut folders = Vec::new();
    for run in 0..2 {
        let dir = base.join(run.to_string());
        write_comparison(&dir, &ctx, &side(&p, "case1", &seeds), &side(&p, "saturated", &seeds)).unwrap();
        folders.push(dir);
    }
    let mut names: Vec<String> =
        std::fs::read_dir(&folders[0]).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert!(
        names.contains(&"report.md".to_string())
            && names.contains(&"paired.png".to_string())
            && names.contains(&"summary.json".to_string()),
        "{names:?}"
    );
    for n in &names {
        assert_eq!(std::fs::read(folders[0].join(n)).unwrap(), std::fs::read(folders[1].join(n)).unwrap(), "{n} differs");
    }
    let _ = std::fs::remove_dir_all(base);
}

#[test]
fn the_digs_csv_round_trips_and_a_bad_line_is_named() {
    let p = r520s();
    let seeds = evaluation_seeds(6);
    let (a, b) = (side(&p, "case2", &seeds), side(&p, "saturated", &seeds));
    let csv = digs_csv(&a, &b, false);
    let (ra, rb) = read_sides("digs.csv", &csv, None).unwrap();
    assert_eq!(ra.digs, a.digs);
    assert_eq!(rb.digs, b.digs);
    // Protocol v1's columns read back without what they lack.
    let (ra, _) = read_sides("digs.csv", &digs_csv(&a, &b, true), None).unwrap();
    assert!(ra.digs.iter().all(|d| d.dig_work_true_j.is_none() && d.wheel_slip_fraction.is_none()));
    assert_eq!(ra.digs[0].payload_true_kg, a.digs[0].payload_true_kg);
    let broken = csv.replacen(",true,", ",maybe,", 1);
    let e = read_sides("digs.csv", &broken, None).unwrap_err().to_string();
    assert!(e.starts_with("digs.csv line ") && e.contains("success = \"maybe\": allowed true, false"), "{e}");
    // A number no dig measures is refused with its line and column, not run through
    // the statistics (an infinite mean never ends a bootstrap).
    for (cell, bad) in [("dig_time_s", "inf"), ("payload_weighed_kg", "NaN"), ("digging_s", "-inf")] {
        let col = loader_gym_report::compare::DIGS_HEADER.split(',').position(|c| c == cell).unwrap();
        let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
        let row = lines.iter().position(|l| l.starts_with("a,") && l.contains(",true,")).unwrap();
        let mut f: Vec<String> = lines[row].split(',').map(str::to_string).collect();
        f[col] = bad.to_string();
        lines[row] = f.join(",");
        let e = read_sides("digs.csv", &(lines.join("\n") + "\n"), None).unwrap_err().to_string();
        assert_eq!(e, format!("digs.csv line {}: {cell} = {bad:?}: allowed a finite number", row + 1));
    }
    let one_sided: String = csv.lines().filter(|l| !l.starts_with("b,")).map(|l| format!("{l}\n")).collect();
    let e = read_sides("digs.csv", &one_sided, None).unwrap_err().to_string();
    assert!(e.contains("same seeds"), "{e}");
}
