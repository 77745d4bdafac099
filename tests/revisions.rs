//! Every published revision keeps its trajectories: for each machine, task and
//! revision on the reduced pile, two seeded episodes under a fixed sequence of
//! actions (the ALC's command nudged by an exact pattern), hashed over observations,
//! rewards, the baseline's commands, end flags and the true payload, against the
//! hash pinned when the revision was published (`tests/revisions.pins`).
//!
//! The pins hold on the platform they were recorded on: the plant calls the C
//! library's transcendental functions, whose code glibc picks by CPU, so another
//! libc or CPU may round the last bits otherwise. There the test says so and passes
//! without comparing. `LOADER_GYM_RECORD_PINS=1` adds the pins the file lacks and
//! never rewrites one that is there.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

use loader_gym_server::gym::{Env, GymConfig, GymConfigInput, REVISIONS};

const SEEDS: [u64; 2] = [11, 12];
const STEPS: usize = 400;
const MACHINES: [&str; 2] = ["r520s", "st14"];
const TASKS: [&str; 2] = ["dig", "full"];

fn pins_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests").join("revisions.pins")
}

/// What the plant's floating-point results depend on beyond its own code.
fn platform_key() -> String {
    let flags = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("flags")).map(|l| l.split(':').nth(1).unwrap_or("").to_string()))
        .unwrap_or_default();
    let flags: Vec<&str> = flags.split_whitespace().collect();
    let cpu: Vec<&str> = ["fma", "avx2", "avx512f"].into_iter().filter(|f| flags.contains(f)).collect();
    // SAFETY: gnu_get_libc_version returns a static NUL-terminated string.
    let libc = unsafe { std::ffi::CStr::from_ptr(libc::gnu_get_libc_version()) }.to_string_lossy().into_owned();
    format!("{} {} glibc-{libc} {}", std::env::consts::OS, std::env::consts::ARCH, cpu.join(" "))
}

/// A 128-bit FNV-1a over the bytes fed to it (two lanes), as hex.
#[derive(Clone, Copy)]
struct Fnv([u64; 2]);

impl Fnv {
    fn new() -> Self {
        Fnv([0xcbf2_9ce4_8422_2325, 0x6c62_272e_07bb_0142])
    }
    fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            for (k, h) in self.0.iter_mut().enumerate() {
                *h ^= b as u64 ^ (k as u64) << 8;
                *h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
    }
    fn hex(self) -> String {
        format!("{:016x}{:016x}", self.0[0], self.0[1])
    }
}

fn config(machine: &str, task: &str, revision: u32) -> GymConfigInput {
    GymConfigInput { machine: machine.into(), task: task.into(), revision, ..Default::default() }
}

/// The k-th action: the baseline's command moved by up to 0.2 either way by a fixed
/// pattern (the Python pins' pattern), clipped to [-1, 1].
fn action(baseline: &[f32], k: usize) -> Vec<f32> {
    (0..baseline.len())
        .map(|i| {
            let nudge = 0.4 * (((7 * k + 3 * i) % 11) as f64 / 10.0 - 0.5);
            (baseline[i] as f64 + nudge).clamp(-1.0, 1.0) as f32
        })
        .collect()
}

fn trajectory_hash(input: GymConfigInput) -> String {
    let cfg = Arc::new(GymConfig::from_input(input).expect("a published revision's config is valid"));
    let mut env = Env::new(cfg.clone());
    let mut obs = vec![0.0f32; cfg.observations.len()];
    let mut h = Fnv::new();
    for (e, seed) in SEEDS.into_iter().enumerate() {
        let mut info = env.reset(seed, e as u32);
        env.observe(&mut obs);
        obs.iter().for_each(|x| h.update(&x.to_le_bytes()));
        for k in 0..STEPS {
            let s = env.step(&action(&info.baseline_action, k));
            env.observe(&mut obs);
            obs.iter().for_each(|x| h.update(&x.to_le_bytes()));
            h.update(&s.reward.to_le_bytes());
            s.info.baseline_action.iter().for_each(|x| h.update(&x.to_le_bytes()));
            h.update(&s.info.payload_true_kg.to_le_bytes());
            h.update(&[s.terminated as u8, s.truncated as u8]);
            info = s.info;
            if s.terminated || s.truncated {
                break;
            }
        }
    }
    h.hex()
}

fn read_pins() -> (String, BTreeMap<String, String>) {
    let text = std::fs::read_to_string(pins_path()).unwrap_or_default();
    let mut platform = String::new();
    let mut pins = BTreeMap::new();
    for line in text.lines().filter(|l| !l.trim().is_empty() && !l.starts_with('#')) {
        match line.split_once(' ') {
            Some(("platform", p)) => platform = p.to_string(),
            Some((key, hash)) => {
                pins.insert(key.to_string(), hash.trim().to_string());
            }
            None => panic!("revisions.pins: a line without a hash: {line}"),
        }
    }
    (platform, pins)
}

fn write_pins(platform: &str, pins: &BTreeMap<String, String>) {
    let mut text = String::from(
        "# Golden trajectory hashes of every published revision (tests/revisions.rs).\n\
         # One line per machine/task/revision on the reduced pile; never edit a line.\n",
    );
    text.push_str(&format!("platform {platform}\n"));
    for (k, v) in pins {
        text.push_str(&format!("{k} {v}\n"));
    }
    std::fs::write(pins_path(), text).unwrap();
}

fn key(machine: &str, task: &str, revision: u32) -> String {
    format!("{machine}/reduced/{task}/r{revision}")
}

#[test]
fn every_published_revision_keeps_its_pinned_trajectories() {
    let (platform, mut pins) = read_pins();
    let here = platform_key();
    let record = std::env::var("LOADER_GYM_RECORD_PINS").as_deref() == Ok("1");
    if !record && platform != here {
        eprintln!(
            "revisions.pins were recorded on '{platform}', this is '{here}': its libm may round the last bits otherwise; not compared"
        );
        return;
    }
    let mut got = BTreeMap::new();
    for m in MACHINES {
        for t in TASKS {
            for r in REVISIONS.iter().map(|r| r.number) {
                got.insert(key(m, t, r), trajectory_hash(config(m, t, r)));
            }
        }
    }
    if record {
        let platform = if pins.is_empty() { here.clone() } else { platform };
        for (k, v) in &got {
            pins.entry(k.clone()).or_insert_with(|| v.clone());
        }
        write_pins(&platform, &pins);
    }
    let missing: Vec<&String> = got.keys().filter(|k| !pins.contains_key(*k)).collect();
    assert!(missing.is_empty(), "revisions without a pin: {missing:?}; record them with LOADER_GYM_RECORD_PINS=1");
    let changed: Vec<&String> = got.iter().filter(|(k, v)| pins[*k] != **v).map(|(k, _)| k).collect();
    assert!(
        changed.is_empty(),
        "these published revisions no longer give their pinned trajectories: {changed:?}. A change of what an env \
         does is a new revision in the table (server/src/gym/revision.rs); published ones never change"
    );
}

#[test]
fn the_hash_tells_revisions_apart_and_repeats() {
    // Guards the guard: the same config hashes the same twice, and revisions whose
    // knobs differ on a path the episode takes hash apart.
    let a = trajectory_hash(config("r520s", "dig", 5));
    assert_eq!(a, trajectory_hash(config("r520s", "dig", 5)));
    assert_ne!(a, trajectory_hash(config("r520s", "dig", 6)));
    assert_ne!(trajectory_hash(config("st14", "dig", 1)), trajectory_hash(config("st14", "dig", 2)));
}

#[test]
fn the_version_history_in_the_docs_is_the_tables() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs").join("revisions.md");
    let want = loader_gym_server::gym::revisions_markdown();
    if std::env::var("LOADER_GYM_WRITE_DOCS").as_deref() == Ok("1") {
        std::fs::write(&path, &want).unwrap();
    }
    let got = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(got == want, "docs/revisions.md differs from the revision table: rewrite it with `loader-gym revisions > docs/revisions.md`");
    for r in REVISIONS {
        assert!(got.contains(&format!("## Revision {}\n", r.number)), "revision {} missing", r.number);
    }
}
