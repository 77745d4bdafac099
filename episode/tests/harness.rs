//! The harness: deterministic per seed whatever the thread count, and its metrics
//! agree with the trace they come from.

use std::sync::Arc;

use loader_gym_controllers::{Alc, Phase, WorkSample, alc_preset, dig_work};
use loader_gym_episode::{EpisodeOptions, run_batch, run_episode};
use loader_gym_plant::{PlantParams, pile_preset, st14};

fn setup() -> (Arc<PlantParams>, Alc, EpisodeOptions) {
    let m = st14();
    let p = alc_preset(&m, "case3").unwrap();
    let opts = EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 90.0, record_trace: true, randomisation: None };
    (Arc::new(PlantParams::new(m, pile_preset("drift159_limestone").unwrap())), Alc::new(p), opts)
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let (params, alc, opts) = setup();
    let seeds: Vec<u64> = (100..108).collect();
    let one = run_batch(&params, &alc, &seeds, 1, &opts);
    let three = run_batch(&params, &alc, &seeds, 3, &opts);
    assert_eq!(one, three);
    let alone = run_episode(&params, &alc, 105, &opts);
    assert_eq!(alone, one[5]);
    assert_ne!(one[0].metrics, one[1].metrics);
}

#[test]
fn metrics_agree_with_the_trace() {
    let (params, alc, opts) = setup();
    let e = run_episode(&params, &alc, 3, &opts);
    assert!(e.metrics.success(), "{:?}", e.metrics);
    let first = e.trace.iter().position(|r| r.phase.is_digging()).unwrap();
    let last = e.trace.iter().position(|r| r.phase == Phase::WeighPose).unwrap();
    let td = e.trace[last].time_s - e.trace[first].time_s;
    assert!((e.metrics.dig_time_s.unwrap() - td).abs() < 1e-9);
    let samples: Vec<WorkSample> = e.trace[first..=last]
        .iter()
        .map(|r| WorkSample {
            hoist_force: r.readings.boom_force,
            curl_force: r.readings.bucket_force,
            hoist_extension: r.readings.boom_extension_m,
            curl_extension: r.readings.bucket_extension_m,
        })
        .collect();
    assert!((e.metrics.dig_work.unwrap() - dig_work(&samples)).abs() < 1e-6 * dig_work(&samples));
    // Weighed within 5 % of the true payload.
    let (w, t) = (e.metrics.payload_weighed_kg.unwrap(), e.metrics.payload_true_kg);
    assert!((w - t).abs() < 0.05 * t, "{w} vs {t}");
}

/// With the sensors' noise, bias and pressure ripple off, the study's Wd on 10 Hz
/// samples is the physical work (`dig_work_true_j`, integrated every physics step)
/// up to sampling; with the noise on, the sensed Wd grows by the noise's |delta d|.
#[test]
fn sensed_work_without_noise_is_the_physical_work() {
    let mut m = loader_gym_plant::r520s();
    let alc = Alc::new(alc_preset(&m, "case2").unwrap());
    let opts = EpisodeOptions { control_period_s: 0.099, time_limit_s: 90.0, record_trace: false, randomisation: None };
    let pile = pile_preset("queens_limestone").unwrap();
    let noisy = run_episode(&Arc::new(PlantParams::new(m.clone(), pile.clone())), &alc, 4, &opts).metrics;
    m.sensors.extension_noise_m = 0.0;
    m.sensors.angle_noise_rad = 0.0;
    m.sensors.pressure_noise_pa = 0.0;
    m.sensors.extension_bias_sd_m = 0.0;
    let clean = run_episode(&Arc::new(PlantParams::new(m, pile)), &alc, 4, &opts).metrics;
    assert!(clean.success() && noisy.success(), "{clean:?} {noisy:?}");
    let (sensed, truth) = (clean.dig_work.unwrap(), clean.dig_work_true_j.unwrap());
    assert!(truth > 1e3 && (sensed - truth).abs() < 0.1 * truth, "sensed {sensed} J, true {truth} J");
    assert!(noisy.dig_work.unwrap() > 1.2 * noisy.dig_work_true_j.unwrap(), "{noisy:?}");
}
