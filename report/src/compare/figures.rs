//! A comparison's figures: paired scatter (each seed's payload and time in the dig,
//! side a against side b, with the diagonal), histograms of payload and td per side,
//! and the traces of each side's median dig (payload and bucket command against
//! time).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::rows::Side;
use crate::plots::{Axes, Figure, Line, PlotResult, colour, err, line_panel, range, render};

struct Paired<'a>(&'a Side, &'a Side);

impl Figure for Paired<'_> {
    fn size(&self) -> (u32, u32) {
        (1100, 520)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> PlotResult {
        let (a, b) = (self.0, self.1);
        let root = root.titled(&format!("{} against {}, seed by seed", a.label, b.label), ("sans-serif", 20)).map_err(err)?;
        let panels = root.split_evenly((1, 2));
        let payload = |d: &super::rows::Dig| if d.success { d.payload_weighed_kg.unwrap_or(0.0) } else { 0.0 };
        let sets: [(&str, Vec<(f64, f64)>); 2] = [
            ("Md weighed, failures as 0 [kg]", a.digs.iter().zip(&b.digs).map(|(x, y)| (payload(y), payload(x))).collect()),
            ("time in the dig [s]", a.digs.iter().zip(&b.digs).map(|(x, y)| (y.digging_s, x.digging_s)).collect()),
        ];
        for (panel, (name, pts)) in panels.iter().zip(sets) {
            let (lo, hi) = range(pts.iter().flat_map(|p| [p.0, p.1]));
            let mut chart = ChartBuilder::on(panel)
                .margin(12)
                .x_label_area_size(45)
                .y_label_area_size(70)
                .build_cartesian_2d(lo..hi, lo..hi)
                .map_err(err)?;
            let (xd, yd) = (format!("{}: {name}", b.label), format!("{}: {name}", a.label));
            chart.configure_mesh().x_desc(xd).y_desc(yd).label_style(("sans-serif", 13)).draw().map_err(err)?;
            chart.draw_series(LineSeries::new([(lo, lo), (hi, hi)], BLACK.mix(0.5).stroke_width(1))).map_err(err)?;
            let c = colour(0);
            chart.draw_series(pts.into_iter().map(move |p| Circle::new(p, 4, c.filled()))).map_err(err)?;
        }
        Ok(())
    }
}

struct Histograms<'a>(&'a Side, &'a Side);

impl Figure for Histograms<'_> {
    fn size(&self) -> (u32, u32) {
        (1100, 440)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> PlotResult {
        let sides = [self.0, self.1];
        let root = root.titled("successful digs", ("sans-serif", 20)).map_err(err)?;
        let panels = root.split_evenly((1, 2));
        let data: [(&str, Vec<Vec<f64>>); 2] = [
            (
                "Md weighed [kg]",
                sides.iter().map(|s| s.digs.iter().filter(|d| d.success).filter_map(|d| d.payload_weighed_kg).collect()).collect(),
            ),
            ("td [s]", sides.iter().map(|s| s.digs.iter().filter(|d| d.success).filter_map(|d| d.dig_time_s).collect()).collect()),
        ];
        for (panel, (name, values)) in panels.iter().zip(data) {
            let (x0, x1) = range(values.iter().flatten().copied());
            let bins = 15;
            let w = (x1 - x0) / bins as f64;
            let mut ymax = 1.0f64;
            let lines: Vec<Line> = sides
                .iter()
                .zip(&values)
                .enumerate()
                .map(|(i, (s, v))| {
                    let mut c = vec![0u32; bins];
                    for &x in v {
                        c[(((x - x0) / w) as usize).min(bins - 1)] += 1;
                    }
                    ymax = ymax.max(c.iter().copied().max().unwrap_or(0) as f64);
                    let mut line = vec![(x0, 0.0)];
                    for (k, &n) in c.iter().enumerate() {
                        line.extend([(x0 + k as f64 * w, n as f64), (x0 + (k + 1) as f64 * w, n as f64)]);
                    }
                    line.push((x1, 0.0));
                    (s.label.clone(), colour(i), line)
                })
                .collect();
            let axes = Axes {
                caption: None,
                x: x0..x1,
                y: 0.0..ymax * 1.15,
                x_desc: name,
                y_desc: "digs",
                legend: SeriesLabelPosition::UpperRight,
            };
            line_panel(panel, &axes, lines)?;
        }
        Ok(())
    }
}

struct Traces<'a>(&'a Side, &'a Side);

impl Figure for Traces<'_> {
    fn size(&self) -> (u32, u32) {
        (1100, 640)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> PlotResult {
        let sides = [self.0, self.1];
        let root = root.titled("each side's median dig (median weighed payload among successes)", ("sans-serif", 18)).map_err(err)?;
        let rows = root.split_evenly((2, 1));
        let traces: Vec<(String, Vec<super::rows::TracePoint>)> = sides
            .iter()
            .filter_map(|s| {
                let seed = s.median_seed()?;
                Some((format!("{} (seed {seed})", s.label), s.trace(seed)?.to_vec()))
            })
            .collect();
        let t0 = |t: &[super::rows::TracePoint]| t.first().map_or(0.0, |p| p.time_s);
        let t_max = traces.iter().map(|(_, t)| t.last().map_or(1.0, |p| p.time_s - t0(t))).fold(1.0f64, f64::max);
        let series = |f: fn(&super::rows::TracePoint) -> f64| -> Vec<Line> {
            traces
                .iter()
                .enumerate()
                .map(|(i, (l, t))| (l.clone(), colour(i), t.iter().map(|p| (p.time_s - t0(t), f(p))).collect()))
                .collect()
        };
        let pay_max = traces.iter().flat_map(|(_, t)| t.iter().map(|p| p.payload_true_kg)).fold(1.0f64, f64::max) * 1.1;
        let axes = Axes {
            caption: None,
            x: 0.0..t_max,
            y: 0.0..pay_max,
            x_desc: "",
            y_desc: "true payload [kg]",
            legend: SeriesLabelPosition::LowerRight,
        };
        line_panel(&rows[0], &axes, series(|p| p.payload_true_kg))?;
        let axes = Axes {
            caption: None,
            x: 0.0..t_max,
            y: -1.1..1.1,
            x_desc: "time from the first recorded step [s]",
            y_desc: "bucket command [-]",
            legend: SeriesLabelPosition::LowerRight,
        };
        line_panel(&rows[1], &axes, series(|p| p.bucket_command))
    }
}

/// Draws the comparison's figures into `dir`; returns the files written.
pub fn plot_comparison(a: &Side, b: &Side, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut files = render(&Paired(a, b), &dir.join("paired"))?;
    files.extend(render(&Histograms(a, b), &dir.join("histograms"))?);
    files.extend(render(&Traces(a, b), &dir.join("traces"))?);
    Ok(files)
}
