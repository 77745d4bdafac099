//! End-to-end tests of the `loader-gym` binary as a newcomer would use it.

use std::process::Command;

fn loader_gym(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_loader-gym")).args(args).env_remove("RUST_BACKTRACE").output().expect("binary runs");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn run_summarises_digs_and_writes_the_per_dig_csv() {
    let dir = std::env::temp_dir().join(format!("loader-gym-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("digs.csv");
    let (ok, out, err) = loader_gym(&[
        "run",
        "--machine",
        "st14",
        "--pile",
        "drift165_granite",
        "--policy",
        "case3",
        "--episodes",
        "4",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("| case3 | ") && out.contains(" % |"), "{out}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 5, "{text}");
    assert!(lines[0].starts_with("variant,seed,outcome,cause,dig_time_s"));
    assert!(lines[1].starts_with("case3,1,success,"), "{}", lines[1]);
}

#[test]
fn a_preset_round_trips_through_a_file_and_a_bad_value_is_named() {
    let dir = std::env::temp_dir().join(format!("loader-gym-cfg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("r520s.toml");
    let (ok, toml, _) = loader_gym(&["preset", "r520s"]);
    assert!(ok);
    std::fs::write(&file, &toml).unwrap();
    let (ok, out, err) = loader_gym(&["check-config", file.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(out.contains("machine r520s"));
    // An endless file is refused at the size limit, not read into memory.
    let (ok, _, err) = loader_gym(&["check-config", "/dev/zero"]);
    assert!(!ok && err.contains("/dev/zero: larger than 16777216 bytes"), "{err}");
    std::fs::write(&file, toml.replace("stroke_m = 0.59", "stroke_m = -1.0")).unwrap();
    let (ok, _, err) = loader_gym(&["check-config", file.to_str().unwrap()]);
    assert!(!ok);
    assert!(err.contains("machine.boom_cylinder.stroke_m") && err.contains("(0, 5]"), "{err}");
}

#[test]
fn run_digs_each_machine_with_its_own_study_policy_and_pile_by_default() {
    // The R520S with no --policy or --pile: Case 2 on the Queen's limestone pile (the
    // ST14's case3 and drift granite are no R520S defaults).
    let (ok, out, err) = loader_gym(&["run", "--machine", "r520s", "--episodes", "2"]);
    assert!(ok, "{err}");
    assert!(out.starts_with("r520s on queens_limestone, 2 digs") && out.contains("| case2 | "), "{out}");
    let (ok, out, err) = loader_gym(&["run", "--episodes", "1"]);
    assert!(ok && out.starts_with("st14 on drift165_granite") && out.contains("| case3 | "), "{out}{err}");
}

#[test]
fn calibrate_writes_beside_the_committed_reports_unless_told_otherwise() {
    // docs/calibration holds the committed reports; a default run must not replace them.
    let (ok, out, err) = loader_gym(&["calibrate", "--help"]);
    assert!(ok, "{err}");
    assert!(out.contains("[default: reports/calibration]") && !out.contains("[default: docs/calibration]"), "{out}");
}

#[test]
fn a_pile_preset_names_the_machine_the_study_dug_it_with() {
    for (pile, machine) in [("queens_limestone", "r520s"), ("drift165_granite", "st14"), ("drift159_limestone", "st14")] {
        let (ok, toml, err) = loader_gym(&["preset", pile]);
        assert!(ok, "{err}");
        assert!(toml.contains(&format!("machine = \"{machine}\"")), "{pile}: {toml}");
    }
}

#[test]
fn unknown_names_list_what_is_allowed() {
    let (ok, _, err) = loader_gym(&["run", "--machine", "st14", "--policy", "case2", "--episodes", "1"]);
    assert!(!ok);
    assert!(err.contains("case3, saturated, operator"), "{err}");
    let (ok, _, err) = loader_gym(&["preset", "cat950"]);
    assert!(!ok);
    assert!(err.contains("r520s, st14"), "{err}");
}

#[test]
fn run_sets_policy_parameters_by_name_and_names_a_bad_one() {
    let (ok, out, err) = loader_gym(&[
        "run",
        "--machine",
        "r520s",
        "--pile",
        "queens_limestone",
        "--policy",
        "case2",
        "--episodes",
        "2",
        "--param",
        "stuck.max_loops=2",
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("| case2 |"), "{out}");
    let (ok, _, err) = loader_gym(&["run", "--machine", "r520s", "--policy", "case2", "--episodes", "1", "--param", "integral_max=-1"]);
    assert!(!ok);
    assert!(err.contains("law.law.integral_max") && err.contains("[0, 1000000000000]"), "{err}");
    let (ok, _, err) = loader_gym(&["run", "--machine", "r520s", "--policy", "case2", "--episodes", "1", "--param", "kp"]);
    assert!(!ok);
    assert!(err.contains("NAME=VALUE"), "{err}");
}

#[test]
fn a_policy_file_out_of_range_is_refused_with_its_field() {
    let dir = std::env::temp_dir().join(format!("loader-gym-policy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("case3.toml");
    let (ok, toml, _) = loader_gym(&["policy-preset", "st14", "case3"]);
    assert!(ok);
    std::fs::write(&file, toml.replace("brake = 0.0", "brake = 2.0")).unwrap();
    let (ok, _, err) = loader_gym(&["run", "--policy-file", file.to_str().unwrap(), "--episodes", "1"]);
    assert!(!ok);
    assert!(err.contains("brake") && err.contains("[0, 1]"), "{err}");
}

#[test]
fn run_films_the_first_dig_as_a_gif_the_same_for_the_same_seed() {
    let dir = std::env::temp_dir().join(format!("loader-gym-gif-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let film = |name: &str| {
        let path = dir.join(name);
        let (ok, out, err) = loader_gym(&[
            "run",
            "--machine",
            "r520s",
            "--pile",
            "queens_limestone",
            "--policy",
            "case2",
            "--episodes",
            "1",
            "--seed",
            "4",
            "--animation",
            path.to_str().unwrap(),
            "--animation-size",
            "160x80",
            "--animation-speed",
            "4",
        ]);
        assert!(ok, "{err}");
        assert!(out.contains("animation of seed 4"), "{out}");
        std::fs::read(path).unwrap()
    };
    let a = film("a.gif");
    assert_eq!(&a[..6], b"GIF89a");
    let mut decoder = gif::DecodeOptions::new().read_info(&a[..]).unwrap();
    assert_eq!((decoder.width(), decoder.height()), (160, 80));
    let mut frames = 0;
    while let Some(f) = decoder.read_next_frame().unwrap() {
        assert!(f.delay >= 1);
        frames += 1;
    }
    assert!(frames > 20, "{frames} frames for a whole dig");
    assert_eq!(a, film("b.gif"), "the same seed films the same dig, byte for byte");
    let (ok, _, err) =
        loader_gym(&["run", "--episodes", "1", "--animation", dir.join("c.gif").to_str().unwrap(), "--animation-size", "10x80"]);
    assert!(!ok && err.contains("--animation-size \"10x80\": width = 10: allowed 32 to 2048 pixels"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn compare_writes_the_protocol_report_and_refuses_a_side_against_itself() {
    let dir = std::env::temp_dir().join(format!("loader-gym-compare-cli-{}", std::process::id()));
    let (ok, out, err) =
        loader_gym(&["compare", "--machine", "r520s", "--a", "case2", "--b", "saturated", "--digs", "10", "--out", dir.to_str().unwrap()]);
    assert!(ok, "{err}");
    let revision = loader_gym_server::gym::LATEST_REVISION;
    assert!(
        out.contains(&format!(
            "case2 against saturated on r520s on queens_limestone, env revision {revision}, 10 digs, seeds 1000000 to 1000009"
        )),
        "{out}"
    );
    assert!(out.contains("| productivity: payload over dig time + 30 s cycle per attempt (+ 10 s per failure) [t/h] | 10 |"), "{out}");
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        md.contains("Evaluation protocol v2: 10 digs on the protocol's first 10 evaluation seeds (a protocol v2 result takes all 100)"),
        "{md}"
    );
    let (ok, _, err) = loader_gym(&["compare", "--a", "case3", "--b", "saturated", "--protocol", "3", "--out", dir.to_str().unwrap()]);
    assert!(!ok && err.contains("--protocol 3: allowed 1, 2"), "{err}");
    let (ok, _, err) = loader_gym(&["compare", "--a", "case3", "--b", "saturated", "--cycle-s=-5", "--out", dir.to_str().unwrap()]);
    assert!(!ok && err.contains("--cycle-s -5: allowed 0 to 3600 s"), "{err}");
    let (ok, _, err) = loader_gym(&["compare", "--machine", "r520s", "--a", "case2", "--b", "case2", "--out", dir.to_str().unwrap()]);
    assert!(!ok && err.contains("both labelled \"case2\""), "{err}");
    let (ok, _, err) = loader_gym(&["compare", "--machine", "r520s", "--a", "case2", "--b", "case9", "--out", dir.to_str().unwrap()]);
    assert!(!ok && err.contains("unknown policy `case9`"), "{err}");
    let (ok, _, err) = loader_gym(&["compare", "--a", "case3", "--b", "saturated", "--digs", "0", "--out", dir.to_str().unwrap()]);
    assert!(!ok && err.contains("--digs 0: allowed 1 to 100000"), "{err}");
    // The same report from the digs CSV, as the Python client asks for it.
    let again = dir.join("again");
    let (ok, out, err) = loader_gym(&[
        "compare-report",
        "--digs",
        dir.join("digs.csv").to_str().unwrap(),
        "--subject",
        "R520S",
        "--machine",
        "r520s",
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("| success [%] | 10 |"), "{out}");
    // A digs CSV with an infinite cell is refused at once, naming the line and column.
    let text = std::fs::read_to_string(dir.join("digs.csv")).unwrap();
    let row = text.lines().position(|l| l.starts_with("a,") && l.contains(",true,")).unwrap();
    let bad: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(k, l)| {
            if k == row {
                l.split(',').enumerate().map(|(c, v)| if c == 5 { "inf" } else { v }).collect::<Vec<_>>().join(",")
            } else {
                l.into()
            }
        })
        .collect();
    std::fs::write(dir.join("bad.csv"), bad.join("\n") + "\n").unwrap();
    let t0 = std::time::Instant::now();
    let args = ["compare-report", "--subject", "R520S", "--machine", "r520s", "--out", again.to_str().unwrap(), "--digs"];
    let (ok, _, err) = loader_gym(&[&args[..], &[dir.join("bad.csv").to_str().unwrap()]].concat());
    assert!(!ok && err.contains(&format!("line {}: dig_time_s = \"inf\": allowed a finite number", row + 1)), "{err}");
    assert!(t0.elapsed() < std::time::Duration::from_secs(5), "took {:?}", t0.elapsed());
    let (ok, out, _) = loader_gym(&["protocol"]);
    assert!(ok && out.contains("\"first_evaluation_seed\": 1000000") && out.contains("\"st14\": {\"overhead_s\": 120"), "{out}");
    let _ = std::fs::remove_dir_all(dir);
}

/// Protocol v1 by name, bit for bit: the report, summary and digs CSV that the code
/// before protocol v2 wrote from the same digs (`tests/golden/compare_v1`, written by
/// that code's `compare --digs 12` and `compare-report`), and its protocol JSON.
#[test]
fn protocol_v1_reports_what_it_reported_bit_for_bit() {
    let golden = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/compare_v1");
    let dir = std::env::temp_dir().join(format!("loader-gym-compare-v1-{}", std::process::id()));
    let g = |n: &str| golden.join(n).to_str().unwrap().to_string();
    let (ok, _, err) = loader_gym(&[
        "compare-report",
        "--protocol",
        "1",
        "--digs",
        &g("digs.csv"),
        "--traces",
        &g("traces.csv"),
        "--subject",
        "r520s golden",
        "--machine",
        "r520s",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    for name in ["report.md", "summary.json", "digs.csv", "traces.csv"] {
        let (got, want) = (std::fs::read(dir.join(name)).unwrap(), std::fs::read(golden.join(name)).unwrap());
        assert!(got == want, "{name} differs from protocol v1's:\n{}", String::from_utf8_lossy(&got));
    }
    let (ok, out, _) = loader_gym(&["protocol", "--protocol", "1"]);
    assert!(ok && out == std::fs::read_to_string(golden.join("protocol.json")).unwrap(), "{out}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn calibrate_against_the_multiscale_pile_reports_the_gap_and_the_field() {
    let dir = std::env::temp_dir().join(format!("loader-gym-calib-{}", std::process::id()));
    let (ok, _, err) = loader_gym(&["calibrate", "--machine", "st14", "--against", "sand", "--out", dir.to_str().unwrap()]);
    assert!(!ok && err.contains("--against sand: allowed rocks, multiscale"), "{err}");
    let (ok, out, err) =
        loader_gym(&["calibrate", "--machine", "st14", "--against", "multiscale", "--episodes", "2", "--out", dir.to_str().unwrap()]);
    assert!(ok, "{err}");
    let md = std::fs::read_to_string(dir.join("st14_multiscale.md")).unwrap();
    assert_eq!(md, out);
    assert!(md.starts_with("# Reduced pile vs multiscale pile: st14 on drift165_granite"), "{md}");
    assert!(md.contains("Multiscale pile as built (seed 1): ") && md.contains("| case3 | multiscale | "), "{md}");
    assert!(md.contains("| case3 | reduced (refitted) | ") && md.contains("gap to multiscale td / Wd / Md"), "{md}");
    assert!(md.contains("- case3: Md 13.4-15.6 t") && md.contains("; multiscale Md -"), "{md}");
    assert!(dir.join("st14_multiscale_force.png").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn calibrate_against_the_sphere_layer_names_it_and_refuses_bad_layers() {
    let dir = std::env::temp_dir().join(format!("loader-gym-calib-spheres-{}", std::process::id()));
    let out = dir.to_str().unwrap();
    let (ok, _, err) = loader_gym(&["calibrate", "--against", "multiscale", "--coarse-solver", "balls", "--out", out]);
    assert!(!ok && err.contains("--coarse-solver balls: allowed rapier, spheres"), "{err}");
    let (ok, _, err) = loader_gym(&["calibrate", "--against", "rocks", "--coarse-solver", "spheres", "--out", out]);
    assert!(!ok && err.contains("allowed only with --against multiscale"), "{err}");
    let (ok, _, err) = loader_gym(&["calibrate", "--against", "multiscale", "--body-size-scale", "5", "--out", out]);
    assert!(!ok && err.contains("multiscale.body_size_scale") && err.contains('2'), "{err}");
    let args = ["calibrate", "--machine", "st14", "--against", "multiscale", "--coarse-solver", "spheres", "--body-size-scale", "0.34"];
    let (ok, out_md, err) = loader_gym(&[&args[..], &["--episodes", "1", "--out", out]].concat());
    assert!(ok, "{err}");
    let md = std::fs::read_to_string(dir.join("st14_multiscale_spheres_x0.34.md")).unwrap();
    assert_eq!(md, out_md);
    assert!(md.contains("`coarse_solver = \"spheres\"`, `body_size_scale = 0.34`") && md.contains("rigid spheres"), "{md}");
    assert!(md.contains("Multiscale pile as built (seed 1): 1019 rigid fragments"), "{md}");
    assert!(dir.join("st14_multiscale_spheres_x0.34_force.png").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn run_uses_the_latest_revision_unless_asked_and_an_unknown_one_is_refused() {
    let run = |revision: &str| {
        loader_gym(&[
            "run",
            "--machine",
            "r520s",
            "--pile",
            "queens_limestone",
            "--policy",
            "case2",
            "--episodes",
            "3",
            "--revision",
            revision,
        ])
    };
    let latest = loader_gym(&["run", "--machine", "r520s", "--pile", "queens_limestone", "--policy", "case2", "--episodes", "3"]);
    assert!(latest.0, "{}", latest.2);
    let named = run(&loader_gym_server::gym::LATEST_REVISION.to_string());
    assert_eq!(latest.1, named.1, "no --revision is not the latest");
    let first = run("1");
    assert!(first.0 && first.1 != latest.1, "revision 1's plant (2 ms) digs otherwise: {}", first.1);
    let (ok, _, err) = run("99");
    assert!(!ok && err.contains("--revision = 99: allowed 0 (the latest"), "{err}");
    let (ok, out, _) = loader_gym(&["revisions"]);
    assert!(ok && out.starts_with("# Env revisions") && out.contains("## Revision 1\n"), "{out}");
}

#[test]
fn counts_of_zero_are_refused_naming_the_flag_and_its_range() {
    for (args, flag, range) in [
        (&["run", "--episodes", "0"][..], "--episodes", "1..=1000000"),
        (&["run", "--threads", "0", "--episodes", "1"][..], "--threads", "1..=1024"),
        (&["reproduce", "--threads", "0"][..], "--threads", "1..=1024"),
        (&["calibrate", "--episodes", "0"][..], "--episodes", "1..=10000"),
        (&["compare", "--a", "case3", "--b", "saturated", "--threads", "0"][..], "--threads", "1..=1024"),
    ] {
        let (ok, _, err) = loader_gym(args);
        assert!(!ok, "{args:?} must fail");
        assert!(err.contains(flag) && err.contains(range), "{args:?}: {err}");
    }
    // A gain that only switches the valve on this machine (#50 item 9).
    let (ok, _, err) = loader_gym(&["run", "--machine", "st14", "--param", "kp=1", "--episodes", "1"]);
    assert!(!ok && err.contains("policy.law.law.kp") && err.contains("on this machine"), "{err}");
}
