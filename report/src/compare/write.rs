//! A comparison's report folder, in the style of `reproduce`: `report.md` (the
//! protocol, the metrics table with intervals and verdicts, the outcomes), the
//! per-dig CSV, the traces CSV, `summary.json` (the table for programs) and the
//! figures.

use std::fmt::Write as _;
use std::path::Path;

use super::figures::plot_comparison;
use super::protocol::{BOOTSTRAP_RESAMPLES, EVALUATION_DIGS, Protocol, evaluation_seeds};
use super::rows::{Side, TRACES_HEADER, digs_csv};
use super::stats::{MetricRow, compare, outcomes};

/// What is being compared, for the report's heading.
#[derive(Debug, Clone, PartialEq)]
pub struct Context {
    /// What was compared: an env's name or the machine and pile ("r520s on queens_limestone").
    pub subject: String,
    /// Wd's scale and unit (kJ; MJ of vehicle units).
    pub work_unit: (f64, &'static str),
    /// The protocol the comparison runs under.
    pub protocol: Protocol,
}

/// Which seeds a side was dug on, as the protocol sees them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Seeds {
    /// All of the protocol's evaluation seeds: a protocol result.
    Protocol,
    /// The protocol's first n evaluation seeds.
    Prefix(usize),
    /// Others.
    Other,
}

fn seeds_of(s: &Side) -> Seeds {
    let used: Vec<u64> = s.digs.iter().map(|d| d.seed).collect();
    if used == evaluation_seeds(EVALUATION_DIGS) {
        Seeds::Protocol
    } else if used == evaluation_seeds(used.len() as u64) {
        Seeds::Prefix(used.len())
    } else {
        Seeds::Other
    }
}

fn num(v: f64, digits: usize) -> String {
    if v.is_finite() { format!("{v:.digits$}") } else { "-".into() }
}

fn digits(key: &str) -> usize {
    match key {
        "score" | "fill_factor" => 3,
        "dig_time" | "dig_work" | "work_per_tonne" => 2,
        "success" | "saturation" | "productivity" | "payload_cv" | "wheel_slip" | "work_per_tonne_true" => 1,
        _ => 0,
    }
}

fn json_num(v: f64) -> String {
    if v.is_finite() { format!("{v}") } else { "null".into() }
}

fn json_str(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

/// The table as Markdown.
pub fn markdown_table(rows: &[MetricRow], a: &str, b: &str) -> String {
    let mut t = format!("| metric | pairs | {a} | {b} | {a} - {b} (95 % CI) | at 95 % |\n|---|---|---|---|---|---|\n");
    for r in rows {
        let d = digits(r.key);
        let _ = writeln!(
            t,
            "| {} | {} | {} [{}, {}] | {} [{}, {}] | {} [{}, {}] | {} |",
            r.name,
            r.n,
            num(r.a.value, d),
            num(r.a.lo, d),
            num(r.a.hi, d),
            num(r.b.value, d),
            num(r.b.lo, d),
            num(r.b.hi, d),
            num(r.diff.value, d),
            num(r.diff.lo, d),
            num(r.diff.hi, d),
            r.verdict(a, b)
        );
    }
    t
}

fn summary_json(ctx: &Context, a: &Side, b: &Side, rows: &[MetricRow]) -> String {
    let est = |e: &super::stats::Estimate| {
        format!("{{\"value\": {}, \"lo\": {}, \"hi\": {}}}", json_num(e.value), json_num(e.lo), json_num(e.hi))
    };
    let metrics: Vec<String> = rows
        .iter()
        .map(|r| {
            format!(
                "    {}: {{\"name\": {}, \"pairs\": {}, \"a\": {}, \"b\": {}, \"diff\": {}, \"verdict\": {}}}",
                json_str(r.key),
                json_str(&r.name),
                r.n,
                est(&r.a),
                est(&r.b),
                est(&r.diff),
                json_str(&r.verdict(&a.label, &b.label))
            )
        })
        .collect();
    let outcome_list = |s: &Side| {
        let o: Vec<String> = outcomes(s).iter().map(|(k, n)| format!("{}: {n}", json_str(k))).collect();
        format!("{{{}}}", o.join(", "))
    };
    format!(
        "{{\n  \"protocol\": {},\n  \"protocol_seeds\": {},\n  \"subject\": {},\n  \"a\": {},\n  \"b\": {},\n  \"digs\": {},\n  \"seeds\": [{}, {}],\n  \"outcomes\": {{\"a\": {}, \"b\": {}}},\n  \"metrics\": {{\n{}\n  }}\n}}\n",
        ctx.protocol.version(),
        seeds_of(a) == Seeds::Protocol,
        json_str(&ctx.subject),
        json_str(&a.label),
        json_str(&b.label),
        a.digs.len(),
        a.digs.first().map_or(0, |d| d.seed),
        a.digs.last().map_or(0, |d| d.seed),
        outcome_list(a),
        outcome_list(b),
        metrics.join(",\n")
    )
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("writing {}: {e}", path.display()))
}

/// Writes the report folder into `out`; returns the Markdown report and the table.
pub fn write_comparison(out: &Path, ctx: &Context, a: &Side, b: &Side) -> Result<(String, Vec<MetricRow>), String> {
    std::fs::create_dir_all(out).map_err(|e| format!("creating {}: {e}", out.display()))?;
    let rows = compare(a, b, ctx.work_unit, &ctx.protocol);
    write(&out.join("digs.csv"), &digs_csv(a, b, ctx.protocol == Protocol::V1))?;
    let version = ctx.protocol.version();
    let mut traces = format!("{TRACES_HEADER}\n");
    for (side, s) in [("a", a), ("b", b)] {
        for (seed, t) in &s.traces {
            for p in t {
                let _ = writeln!(traces, "{side},{seed},{},{},{}", p.time_s, p.bucket_command, p.payload_true_kg);
            }
        }
    }
    write(&out.join("traces.csv"), &traces)?;
    let (first, last) = (a.digs.first().map_or(0, |d| d.seed), a.digs.last().map_or(0, |d| d.seed));
    let seeds = match seeds_of(a) {
        Seeds::Protocol => "the protocol's evaluation seeds".to_string(),
        Seeds::Prefix(n) => {
            format!("the protocol's first {n} evaluation seeds (a protocol v{version} result takes all {EVALUATION_DIGS})")
        }
        Seeds::Other => "seeds chosen by the caller, not the protocol's".to_string(),
    };
    let score = match ctx.protocol {
        Protocol::V1 => "Score: weighed payload over all digs (a failure loads 0) per second of dig time (entry to breakout or to \
                         the failure) over all digs."
            .to_string(),
        Protocol::V2 { cycle, rated_payload_kg } => format!(
            "Score: productivity, weighed payload over all attempts (a failure loads 0) per hour of their time, each attempt \
             charged its time in the dig (entry to breakout or to the failure) and the machine's cycle overhead of {:.0} s, a \
             failed one a re-approach of {:.0} s besides (`--cycle-s` for a site's own). Success: Wilson score intervals, the \
             difference by Newcombe's paired interval. Fill factor over the bucket's rated {rated_payload_kg:.0} kg (heaped \
             capacity at the pile's bulk density).",
            cycle.overhead_s, cycle.reapproach_s
        ),
    };
    let mut md = format!(
        "# {} against {}: {}\n\nEvaluation protocol v{version}: {} digs on {seeds} ({first} to {last}), each seed \
         dug by both sides (common random numbers). Intervals: 95 % percentile bootstrap over seeds, {BOOTSTRAP_RESAMPLES} \
         resamples; differences paired by seed; td, Wd and Md over the seeds where both succeeded. {score}\n\n",
        a.label,
        b.label,
        ctx.subject,
        a.digs.len()
    );
    md += &markdown_table(&rows, &a.label, &b.label);
    md += "\n## Outcomes\n\n| outcome | ";
    let _ = writeln!(md, "{} | {} |\n|---|---|---|", a.label, b.label);
    let (oa, ob) = (outcomes(a), outcomes(b));
    let count = |o: &[(String, usize)], k: &str| o.iter().find(|(x, _)| x == k).map_or(0, |(_, n)| *n);
    // a's outcomes in its order, then those only b had.
    for (k, _) in oa.iter().chain(ob.iter().filter(|(k, _)| count(&oa, k) == 0)) {
        let _ = writeln!(md, "| {k} | {} | {} |", count(&oa, k), count(&ob, k));
    }
    md += "\nPer-dig data: [digs.csv](digs.csv); traces: [traces.csv](traces.csv); the table for programs: \
           [summary.json](summary.json).\n\n![paired](paired.png)\n\n![histograms](histograms.png)\n\n![traces](traces.png)\n";
    write(&out.join("summary.json"), &summary_json(ctx, a, b, &rows))?;
    plot_comparison(a, b, out)?;
    write(&out.join("report.md"), &md)?;
    Ok((md, rows))
}
