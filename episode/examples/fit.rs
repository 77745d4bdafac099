//! The field study's R520S comparison (or any machine's policies) under parameter
//! overrides, without rebuilding: pile fields as `pile.NAME=V`, machine fields as
//! `machine.PATH=V` (dotted), policy fields as `policy.NAME=V` (any `AlcParams::with`
//! name), variability multipliers as `var.SOURCE=V`; `profile=LEAN` gives the bucket
//! its geometric profile (back lean LEAN m, the top plate from the rating); `jam=S`
//! the pile preset's fragment jams at S times their spacing (then `pile.jam.NAME=V`); `intake=1` the
//! flux through the moving opening. Prints
//! each policy's success, failures by mechanism, td, Wd sensed and true, Md, and the share of
//! successful digs that ended with the bucket full to what it holds at its pitch.
//! `cargo run --release -p loader-gym-episode --example fit -- r520s queens_limestone 40 saturated,case1,case2 pile.curl_factor=1.2`
use std::sync::Arc;

use loader_gym_controllers::*;
use loader_gym_episode::*;
use loader_gym_plant::{BucketProfile, Intake, JamParams, PlantParams, Variation, jam_preset, machine_preset, pile_preset};

fn set(table: &mut toml::Table, path: &str, v: f64) {
    let mut keys: Vec<&str> = path.split('.').collect();
    let last = keys.pop().unwrap();
    let mut t = table;
    for k in keys {
        t = t.get_mut(k).and_then(|x| x.as_table_mut()).unwrap_or_else(|| panic!("no table {k} in {path}"));
    }
    // Fields left out when at their default (serde's skip_serializing_if) are floats.
    let slot = t.entry(last).or_insert(toml::Value::Float(0.0));
    *slot = if slot.is_integer() { toml::Value::Integer(v as i64) } else { toml::Value::Float(v) };
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mut m = machine_preset(&a[1]).unwrap();
    let mut pile = pile_preset(&a[2]).unwrap();
    let n: u64 = a[3].parse().unwrap();
    let policies: Vec<&str> = a[4].split(',').collect();
    let setup = StudySetup::of(&m).unwrap();
    let mut rnd = Randomisation::study(setup.lip_to_toe_m);
    let mut policy_sets = Vec::new();
    let mut trace_seed = None;
    let mut per_seed = false;
    let mut trace_dt = 0.2;
    for kv in &a[5..] {
        let (k, v) = kv.split_once('=').unwrap();
        let v: f64 = v.parse().unwrap();
        if let Some(f) = k.strip_prefix("pile.") {
            let mut t = toml::Table::try_from(&pile).unwrap();
            set(&mut t, f, v);
            pile = t.try_into().unwrap();
        } else if let Some(f) = k.strip_prefix("machine.") {
            let mut t = toml::Table::try_from(&m).unwrap();
            set(&mut t, f, v);
            m = t.try_into().unwrap();
        } else if let Some(f) = k.strip_prefix("policy.") {
            policy_sets.push((f.to_string(), v));
        } else if k == "profile" {
            let (b, floor) = (&m.bucket, m.bucket_floor_length());
            m.bucket.profile = Some(
                BucketProfile::rated(floor, b.opening_height_m, b.width_m, v, b.heaped_volume_m3).expect("no profile gives the rating"),
            );
        } else if k == "intake" {
            pile.intake = if v > 0.0 { Intake::Sweep } else { Intake::LipArc };
        } else if k == "jam" {
            let preset = jam_preset(&pile.name).expect("a pile preset's jams");
            pile.jam = Some(JamParams { spacing_m: v * preset.spacing_m, ..preset });
        } else if k == "per_seed" {
            per_seed = v > 0.0;
        } else if k == "trace_dt" {
            trace_dt = v;
        } else if k == "trace" {
            trace_seed = Some(v as u64);
        } else if let Some(f) = k.strip_prefix("var.") {
            let i = Variation::SOURCES.iter().position(|s| *s == f).unwrap();
            rnd.sources[i] = (v, v);
        } else {
            panic!("unknown override {k}");
        }
    }
    let mut pp = PlantParams::new(m.clone(), pile);
    pp.initial.lip_to_toe_m = setup.lip_to_toe_m;
    pp.validate().unwrap();
    let params = Arc::new(pp);
    let seeds: Vec<u64> = (1..=n).collect();
    for name in policies {
        let mut p = alc_preset(&m, name).unwrap();
        for (k, v) in &policy_sets {
            if let Ok(q) = p.with(k, *v) {
                p = q;
            }
        }
        if let Some(seed) = trace_seed {
            let mut sim = Simulator::new(params.clone(), Alc::new(p.clone()), p.control_period_s, seed).unwrap();
            let (initial, variation) = rnd.draw(seed, &params.initial);
            sim.reset_varied(seed, &initial, &variation);
            let mut next = 0.0;
            while sim.time() < 60.0 {
                let cmd = sim.act();
                let (r, t) = (*sim.readings(), *sim.truth());
                if sim.time() >= next && sim.phase() != Phase::EntryPose {
                    next += trace_dt;
                    println!(
                        "{:5.2} {:10} fS {:7.0} pen {:6.0} x {:5.2} z {:5.2} h {:4.2} ext {:.3} fB {:6.0} curl {:6.0} cmd {:5.2} {:?} br {:.1} kg {:4.0} flr {:5.0} lift {}",
                        sim.time(),
                        format!("{:?}", sim.phase()),
                        r.boom_force,
                        t.pile_force_n,
                        t.lip_x_m,
                        t.lip_z_m,
                        t.depth_m,
                        r.bucket_extension_m,
                        t.bucket_force_n,
                        t.curl_force_n,
                        cmd.bucket,
                        cmd.gear,
                        cmd.brake,
                        t.payload_kg,
                        t.floor_force_n,
                        t.front_lifted
                    );
                }
                if sim.phase().is_terminal() || sim.step(&cmd).is_err() {
                    break;
                }
            }
        }
        let opts =
            EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 120.0, record_trace: false, randomisation: Some(rnd) };
        let digs: Vec<DigMetrics> = run_batch(&params, &Alc::new(p), &seeds, 2, &opts).into_iter().map(|e| e.metrics).collect();
        if per_seed {
            for d in &digs {
                println!(
                    "  seed {:3} {:48} td {:6.2} Md {:5.0} loops {} peak {:.0}",
                    d.seed,
                    d.outcome_label(),
                    d.dig_time_s.unwrap_or(f64::NAN),
                    d.payload_weighed_kg.unwrap_or(f64::NAN),
                    d.stuck_loops,
                    d.peak_boom_force
                );
            }
        }
        let s = Summary::of(&digs);
        let mut fails = std::collections::BTreeMap::<String, usize>::new();
        for d in digs.iter().filter(|d| !d.success()) {
            *fails.entry(d.cause.map_or(d.outcome.to_string(), |c| c.to_string())).or_default() += 1;
        }
        let (u, _) = work_unit(m.sensors.force_scale);
        let ok: Vec<&DigMetrics> = digs.iter().filter(|d| d.success()).collect();
        let full = ok.iter().filter(|d| d.fill_fraction >= 0.99).count() as f64 / ok.len().max(1) as f64;
        println!(
            "{name:10} ok {:3.0}% td {:6.2} ± {:5.2}  Wd {:6.2} ± {:5.2} (true {:6.2} kJ)  Md {:5.0} ± {:4.0}  full {:3.0}%  sat {:3.0}%  {:?}",
            100.0 * s.success_rate,
            s.dig_time_s.mean,
            s.dig_time_s.sd,
            s.dig_work.mean / u,
            s.dig_work.sd / u,
            s.dig_work_true_j.mean / 1e3,
            s.payload_weighed_kg.mean,
            s.payload_weighed_kg.sd,
            100.0 * full,
            100.0 * s.saturation_fraction.mean,
            fails
        );
    }
}
