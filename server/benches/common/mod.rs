//! What the server benches share: the median of a sample, and its median and range
//! as a table cell; the wire as they drive it (`wire`). Each bench uses part of it.
#![allow(dead_code)]

pub mod wire;

/// Median of a sample (the upper of the two middle values for an even count).
pub fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[s.len() / 2]
}

/// "median (min-max)" of a sample, to `digits` decimals.
pub fn spread(v: &[f64], digits: usize) -> String {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    format!("{:.digits$} ({:.digits$}-{:.digits$})", s[s.len() / 2], s[0], s[s.len() - 1])
}
