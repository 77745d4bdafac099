//! A comparison's data: one row per dig and side, and the dig traces, with their CSV
//! form (what `loader-gym compare` writes and `compare-report` reads back, so a
//! client in another language can hand its digs to the same report).

use loader_gym_controllers::DigMetrics;
use loader_gym_episode::TraceRow;

/// One dig of one side.
#[derive(Debug, Clone, PartialEq)]
pub struct Dig {
    /// The dig's reset seed.
    pub seed: u64,
    /// A weighed load.
    pub success: bool,
    /// "success", or the failure with its mechanism.
    pub outcome: String,
    /// td: entry to breakout [s], when it broke out.
    pub dig_time_s: Option<f64>,
    /// Time in the dig: entry to breakout, or to the failure [s].
    pub digging_s: f64,
    /// Wd [sensed units * m], when it broke out.
    pub dig_work: Option<f64>,
    /// Md, weighed [kg], on success.
    pub payload_weighed_kg: Option<f64>,
    /// True mass in the bucket at the end [kg].
    pub payload_true_kg: f64,
    /// Fraction of the dig the bucket command was at a stop [-].
    pub saturation_fraction: f64,
    /// The physical actuator work over td [J], where the simulator reported it.
    pub dig_work_true_j: Option<f64>,
    /// Fraction of the dig the tyres slipped [-], where the simulator reported it and
    /// the dig entered the pile.
    pub wheel_slip_fraction: Option<f64>,
}

impl From<&DigMetrics> for Dig {
    fn from(d: &DigMetrics) -> Self {
        Dig {
            seed: d.seed,
            success: d.success(),
            outcome: d.outcome_label(),
            dig_time_s: d.dig_time_s,
            digging_s: d.digging_s,
            dig_work: d.dig_work,
            payload_weighed_kg: d.payload_weighed_kg,
            payload_true_kg: d.payload_true_kg,
            saturation_fraction: d.saturation_fraction,
            dig_work_true_j: d.dig_work_true_j,
            wheel_slip_fraction: d.wheel_slip_fraction,
        }
    }
}

/// One sample of a dig's trace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TracePoint {
    /// Simulated time [s].
    pub time_s: f64,
    /// Bucket valve command [-1, 1].
    pub bucket_command: f64,
    /// True mass in the bucket [kg].
    pub payload_true_kg: f64,
}

impl From<&TraceRow> for TracePoint {
    fn from(r: &TraceRow) -> Self {
        TracePoint { time_s: r.time_s, bucket_command: r.command.bucket, payload_true_kg: r.payload_true_kg }
    }
}

/// Every dig of one side, in seed order, and the traces of some.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Side {
    /// What the side is ("case2", "agent", a file's name).
    pub label: String,
    /// Its digs.
    pub digs: Vec<Dig>,
    /// Traces by seed (at least the median dig's, for the figure).
    pub traces: Vec<(u64, Vec<TracePoint>)>,
}

impl Side {
    /// The seed of the successful dig with the median weighed payload, else the first.
    pub fn median_seed(&self) -> Option<u64> {
        let mut ok: Vec<&Dig> = self.digs.iter().filter(|d| d.success).collect();
        ok.sort_by(|a, b| a.payload_weighed_kg.unwrap_or(0.0).total_cmp(&b.payload_weighed_kg.unwrap_or(0.0)).then(a.seed.cmp(&b.seed)));
        ok.get(ok.len() / 2).map(|d| d.seed).or(self.digs.first().map(|d| d.seed))
    }

    /// The trace of `seed`, if kept.
    pub fn trace(&self, seed: u64) -> Option<&[TracePoint]> {
        self.traces.iter().find(|(s, _)| *s == seed).map(|(_, t)| t.as_slice())
    }
}

/// The per-dig CSV's header: protocol v1's columns, then the physical work over td
/// and the wheel slip (empty where unknown).
pub const DIGS_HEADER: &str = "side,label,seed,success,outcome,dig_time_s,digging_s,dig_work,payload_weighed_kg,payload_true_kg,saturation_fraction,dig_work_true_j,wheel_slip_fraction";

/// The per-dig CSV's header under protocol v1 (read, and written by `--protocol v1`).
pub const DIGS_HEADER_V1: &str =
    "side,label,seed,success,outcome,dig_time_s,digging_s,dig_work,payload_weighed_kg,payload_true_kg,saturation_fraction";

/// The traces CSV's header.
pub const TRACES_HEADER: &str = "side,seed,time_s,bucket_command,payload_true_kg";

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| x.to_string())
}

fn clean(s: &str) -> String {
    s.replace([',', '\n', '\r'], ";")
}

/// One CSV line of a dig ("a" or "b" side), under `DIGS_HEADER`.
pub fn dig_line(side: &str, label: &str, d: &Dig) -> String {
    format!("{},{},{}", dig_line_v1(side, label, d), opt(d.dig_work_true_j), opt(d.wheel_slip_fraction))
}

/// One CSV line of a dig under `DIGS_HEADER_V1`.
pub fn dig_line_v1(side: &str, label: &str, d: &Dig) -> String {
    format!(
        "{side},{},{},{},{},{},{},{},{},{},{}",
        clean(label),
        d.seed,
        d.success,
        clean(&d.outcome),
        opt(d.dig_time_s),
        d.digging_s,
        opt(d.dig_work),
        opt(d.payload_weighed_kg),
        d.payload_true_kg,
        d.saturation_fraction
    )
}

/// A function writing one dig's CSV line.
pub type DigLine = fn(&str, &str, &Dig) -> String;

/// The digs CSV's header and line function: protocol v1's columns (`v1`), or all.
pub fn digs_format(v1: bool) -> (&'static str, DigLine) {
    if v1 { (DIGS_HEADER_V1, dig_line_v1) } else { (DIGS_HEADER, dig_line) }
}

/// Both sides' digs as CSV, interleaved by seed (a then b); `v1`: protocol v1's
/// columns only.
pub fn digs_csv(a: &Side, b: &Side, v1: bool) -> String {
    let (header, line) = digs_format(v1);
    let mut out = format!("{header}\n");
    for (x, y) in a.digs.iter().zip(&b.digs) {
        out += &format!("{}\n{}\n", line("a", &a.label, x), line("b", &b.label, y));
    }
    out
}

/// A CSV that cannot be read, with the line and the column.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file} line {line}: {message}")]
pub struct CsvError {
    /// Which file.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

fn fields<'a>(file: &str, text: &'a str, headers: &[&str]) -> Result<Vec<(usize, Vec<&'a str>)>, CsvError> {
    let mut lines = text.lines().enumerate();
    let err = |line: usize, message: String| CsvError { file: file.to_string(), line, message };
    let header = match lines.next() {
        Some((_, h)) => match headers.iter().find(|x| h.trim() == **x) {
            Some(x) => *x,
            None => return Err(err(1, format!("header {h:?}: expected {:?}", headers.join("\" or \"")))),
        },
        None => return Err(err(1, "empty file".into())),
    };
    let n = header.split(',').count();
    lines
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            let f: Vec<&str> = l.split(',').collect();
            if f.len() == n { Ok((i + 1, f)) } else { Err(err(i + 1, format!("{} fields: expected {n}", f.len()))) }
        })
        .collect()
}

fn num<T: std::str::FromStr>(file: &str, line: usize, name: &str, v: &str) -> Result<T, CsvError> {
    v.trim().parse().map_err(|_| CsvError { file: file.into(), line, message: format!("{name} = {v:?}: not a number") })
}

/// A finite number: "inf" and "NaN" parse as floats but no dig measures them, and
/// the statistics would run on them (a bootstrap over an infinite mean never ends).
fn finite(file: &str, line: usize, name: &str, v: &str) -> Result<f64, CsvError> {
    let x: f64 = num(file, line, name, v)?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(CsvError { file: file.into(), line, message: format!("{name} = {v:?}: allowed a finite number") })
    }
}

fn opt_num(file: &str, line: usize, name: &str, v: &str) -> Result<Option<f64>, CsvError> {
    if v.trim().is_empty() { Ok(None) } else { finite(file, line, name, v).map(Some) }
}

/// Reads both sides from a digs CSV (and traces, when given); the sides must have
/// the same seeds in the same order.
pub fn read_sides(digs_file: &str, digs: &str, traces: Option<&str>) -> Result<(Side, Side), CsvError> {
    let (mut a, mut b) = (Side::default(), Side::default());
    for (line, f) in fields(digs_file, digs, &[DIGS_HEADER, DIGS_HEADER_V1])? {
        let side = match f[0] {
            "a" => &mut a,
            "b" => &mut b,
            other => return Err(CsvError { file: digs_file.into(), line, message: format!("side = {other:?}: allowed a, b") }),
        };
        side.label = f[1].to_string();
        let success = match f[3] {
            "true" | "True" => true,
            "false" | "False" => false,
            other => return Err(CsvError { file: digs_file.into(), line, message: format!("success = {other:?}: allowed true, false") }),
        };
        side.digs.push(Dig {
            seed: num(digs_file, line, "seed", f[2])?,
            success,
            outcome: f[4].to_string(),
            dig_time_s: opt_num(digs_file, line, "dig_time_s", f[5])?,
            digging_s: finite(digs_file, line, "digging_s", f[6])?,
            dig_work: opt_num(digs_file, line, "dig_work", f[7])?,
            payload_weighed_kg: opt_num(digs_file, line, "payload_weighed_kg", f[8])?,
            payload_true_kg: finite(digs_file, line, "payload_true_kg", f[9])?,
            saturation_fraction: finite(digs_file, line, "saturation_fraction", f[10])?,
            dig_work_true_j: f.get(11).map_or(Ok(None), |v| opt_num(digs_file, line, "dig_work_true_j", v))?,
            wheel_slip_fraction: f.get(12).map_or(Ok(None), |v| opt_num(digs_file, line, "wheel_slip_fraction", v))?,
        });
    }
    let seeds = |s: &Side| s.digs.iter().map(|d| d.seed).collect::<Vec<_>>();
    if a.digs.is_empty() || seeds(&a) != seeds(&b) {
        return Err(CsvError {
            file: digs_file.into(),
            line: 0,
            message: format!("sides a and b must have the same seeds, in order ({} and {} digs)", a.digs.len(), b.digs.len()),
        });
    }
    if let Some(text) = traces {
        for (line, f) in fields("traces", text, &[TRACES_HEADER])? {
            let seed: u64 = num("traces", line, "seed", f[1])?;
            let point = TracePoint {
                time_s: finite("traces", line, "time_s", f[2])?,
                bucket_command: finite("traces", line, "bucket_command", f[3])?,
                payload_true_kg: finite("traces", line, "payload_true_kg", f[4])?,
            };
            let side = if f[0] == "a" { &mut a } else { &mut b };
            match side.traces.last_mut() {
                Some((s, t)) if *s == seed => t.push(point),
                _ => side.traces.push((seed, vec![point])),
            }
        }
    }
    Ok((a, b))
}
