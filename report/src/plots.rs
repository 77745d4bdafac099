//! Figures of an experiment, as PNG and SVG: dig-efficiency scatter (payload vs dig
//! time and vs work), histograms of payload and work, and the traces of each
//! variant's nominal dig side by side (boom and bucket forces with fT, valve
//! commands, normalised extensions, against time from entry).

use std::path::{Path, PathBuf};
use std::sync::Once;

use loader_gym_controllers::{DigMetrics, Phase, work_unit};
use loader_gym_episode::TraceRow;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::run::ExperimentResult;

pub(crate) type PlotResult = Result<(), String>;

pub(crate) fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// A figure that can draw itself on any backend.
pub(crate) trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> PlotResult;
}

static FONT: Once = Once::new();

fn register_font() {
    // Bundled DejaVu Sans: no system fonts needed on a fresh machine.
    FONT.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    });
}

pub(crate) fn render(fig: &impl Figure, stem: &Path) -> Result<Vec<PathBuf>, String> {
    register_font();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    {
        let root = BitMapBackend::new(&png, fig.size()).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        fig.draw(&root)?;
        root.present().map_err(err)?;
    }
    {
        let root = SVGBackend::new(&svg, fig.size()).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        fig.draw(&root)?;
        root.present().map_err(err)?;
    }
    Ok(vec![png, svg])
}

pub(crate) fn colour(i: usize) -> RGBColor {
    const C: [RGBColor; 6] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
        RGBColor(23, 190, 207),
    ];
    C[i % C.len()]
}

pub(crate) fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-9 + hi.abs() * 0.05);
    (lo - pad, hi + pad)
}

/// An x-axis of the scatter: a dig's value, given the work unit.
type Axis = fn(&DigMetrics, f64) -> Option<f64>;

struct Scatter<'a>(&'a ExperimentResult);

impl Figure for Scatter<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 520)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> PlotResult {
        let r = self.0;
        let (unit, unit_name) = work_unit(r.force_scale);
        let root = root.titled(&r.experiment.title, ("sans-serif", 22)).map_err(err)?;
        let panels = root.split_evenly((1, 2));
        let pts = |i: usize, x: Axis| -> Vec<(f64, f64)> {
            r.variants[i].digs.iter().filter(|d| d.success()).filter_map(|d| Some((x(d, unit)?, d.payload_weighed_kg?))).collect()
        };
        let work_name = format!("dig work Wd [{unit_name}]");
        let axes: [(&str, Axis); 2] = [("dig time td [s]", |d, _| d.dig_time_s), (&work_name, |d, u| d.dig_work.map(|w| w / u))];
        for (panel, (xname, xf)) in panels.iter().zip(axes) {
            let all: Vec<(f64, f64)> = (0..r.variants.len()).flat_map(|i| pts(i, xf)).collect();
            let (x0, x1) = range(all.iter().map(|p| p.0));
            let (y0, y1) = range(all.iter().map(|p| p.1));
            let mut chart = ChartBuilder::on(panel)
                .margin(12)
                .x_label_area_size(45)
                .y_label_area_size(65)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(err)?;
            chart.configure_mesh().x_desc(xname).y_desc("payload Md, weighed [kg]").label_style(("sans-serif", 14)).draw().map_err(err)?;
            for (i, v) in r.variants.iter().enumerate() {
                let c = colour(i);
                chart
                    .draw_series(pts(i, xf).into_iter().map(move |p| Circle::new(p, 5, c.filled())))
                    .map_err(err)?
                    .label(v.variant.label.clone())
                    .legend(move |(x, y)| Circle::new((x + 8, y), 5, c.filled()));
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()
                .map_err(err)?;
        }
        Ok(())
    }
}

struct Histograms<'a>(&'a ExperimentResult);

impl Figure for Histograms<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 480)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> PlotResult {
        let r = self.0;
        let (unit, unit_name) = work_unit(r.force_scale);
        let root = root.titled(&format!("{}: distributions over successful digs", r.experiment.title), ("sans-serif", 20)).map_err(err)?;
        let panels = root.split_evenly((1, 2));
        let per_variant = |f: fn(&DigMetrics, f64) -> Option<f64>| -> Vec<Vec<f64>> {
            r.variants.iter().map(|v| v.digs.iter().filter(|d| d.success()).filter_map(|d| f(d, unit)).collect()).collect()
        };
        let work_name = format!("dig work Wd [{unit_name}]");
        let data = [
            ("payload Md, weighed [kg]", per_variant(|d, _| d.payload_weighed_kg)),
            (work_name.as_str(), per_variant(|d, u| d.dig_work.map(|w| w / u))),
        ];
        for (panel, (name, values)) in panels.iter().zip(data) {
            let all: Vec<f64> = values.iter().flatten().copied().collect();
            let (x0, x1) = range(all.iter().copied());
            let bins = 15;
            let w = (x1 - x0) / bins as f64;
            let counts: Vec<Vec<u32>> = (0..r.variants.len())
                .map(|i| {
                    let mut c = vec![0u32; bins];
                    for &v in &values[i] {
                        c[(((v - x0) / w) as usize).min(bins - 1)] += 1;
                    }
                    c
                })
                .collect();
            let ymax = counts.iter().flatten().copied().max().unwrap_or(1).max(1) as f64 * 1.15;
            let lines = r
                .variants
                .iter()
                .zip(&counts)
                .enumerate()
                .map(|(i, (v, c))| {
                    let mut line = vec![(x0, 0.0)];
                    for (b, &n) in c.iter().enumerate() {
                        line.extend([(x0 + b as f64 * w, n as f64), (x0 + (b + 1) as f64 * w, n as f64)]);
                    }
                    line.push((x1, 0.0));
                    (v.variant.label.clone(), colour(i), line)
                })
                .collect();
            let axes =
                Axes { caption: None, x: x0..x1, y: 0.0..ymax, x_desc: name, y_desc: "digs", legend: SeriesLabelPosition::UpperRight };
            line_panel(panel, &axes, lines)?;
        }
        Ok(())
    }
}

struct Traces<'a>(&'a ExperimentResult);

/// A labelled line: legend label, colour, points.
pub(crate) type Line = (String, RGBColor, Vec<(f64, f64)>);

/// Axes of a line panel.
pub(crate) struct Axes<'a> {
    pub caption: Option<&'a str>,
    pub x: std::ops::Range<f64>,
    pub y: std::ops::Range<f64>,
    pub x_desc: &'a str,
    pub y_desc: &'a str,
    pub legend: SeriesLabelPosition,
}

/// One panel of labelled lines with a legend.
pub(crate) fn line_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, axes: &Axes, lines: Vec<Line>) -> PlotResult {
    let mut b = ChartBuilder::on(area);
    if let Some(c) = axes.caption {
        b.caption(c, ("sans-serif", 16));
    }
    let mut chart =
        b.margin(8).x_label_area_size(40).y_label_area_size(60).build_cartesian_2d(axes.x.clone(), axes.y.clone()).map_err(err)?;
    chart.configure_mesh().x_desc(axes.x_desc).y_desc(axes.y_desc).label_style(("sans-serif", 13)).draw().map_err(err)?;
    for (label, c, points) in lines {
        chart
            .draw_series(LineSeries::new(points, c.stroke_width(2)))
            .map_err(err)?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(axes.legend.clone())
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    Ok(())
}

/// Rows of a nominal trace from 1 s before entry to 2 s after breakout, with time
/// measured from entry.
fn window(trace: &[TraceRow]) -> (f64, Vec<&TraceRow>) {
    let entry = trace.iter().find(|r| r.phase.is_digging()).map_or(0.0, |r| r.time_s);
    let end = trace.iter().find(|r| r.phase == Phase::WeighPose).map_or(f64::INFINITY, |r| r.time_s + 2.0);
    (entry, trace.iter().filter(|r| r.time_s >= entry - 1.0 && r.time_s <= end).collect())
}

impl Figure for Traces<'_> {
    fn size(&self) -> (u32, u32) {
        (380 * self.0.variants.len().max(1) as u32 + 60, 860)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> PlotResult {
        let r = self.0;
        let (fscale, funit) = if r.force_scale == 1.0 { (1e3, "kN") } else { (1e6, "MN, vehicle units") };
        let root = root.titled(&format!("{}: nominal digs", r.experiment.title), ("sans-serif", 20)).map_err(err)?;
        let cols = root.split_evenly((1, r.variants.len().max(1)));
        let windows: Vec<(f64, Vec<&TraceRow>)> = r.variants.iter().map(|v| window(&v.nominal)).collect();
        let t_max = windows.iter().flat_map(|(e, rows)| rows.iter().map(move |x| x.time_s - e)).fold(1.0f64, f64::max);
        let targets = r.variants.iter().filter_map(|v| v.target()).fold(0.0f64, f64::max) / fscale;
        let f_max = windows
            .iter()
            .flat_map(|(_, rows)| rows.iter().map(|x| x.readings.boom_force.max(x.readings.bucket_force) / fscale))
            .fold(targets, f64::max)
            * 1.1;
        let f_min = windows
            .iter()
            .flat_map(|(_, rows)| rows.iter().map(|x| x.readings.boom_force.min(x.readings.bucket_force) / fscale))
            .fold(0.0f64, f64::min)
            * 1.1;
        for (k, (col, v)) in cols.iter().zip(&r.variants).enumerate() {
            let (entry, rows) = &windows[k];
            let rows_area = col.split_evenly((3, 1));
            let t = |x: &TraceRow| x.time_s - entry;
            let caption = format!("{} (seed {})", v.variant.label, v.nominal_seed);
            let series = |f: &dyn Fn(&TraceRow) -> f64| -> Vec<(f64, f64)> { rows.iter().map(|x| (t(x), f(x))).collect() };
            // Forces, with the admittance target.
            let mut forces = vec![
                ("boom fS".to_string(), colour(0), series(&|x| x.readings.boom_force / fscale)),
                ("bucket".to_string(), colour(1), series(&|x| x.readings.bucket_force / fscale)),
            ];
            if let Some(ft) = v.target() {
                forces.push(("fT".to_string(), BLACK, vec![(-1.0, ft / fscale), (t_max, ft / fscale)]));
            }
            let y_desc = format!("force [{funit}]");
            let axes = Axes {
                caption: Some(&caption),
                x: -1.0..t_max,
                y: f_min..f_max,
                x_desc: "",
                y_desc: &y_desc,
                legend: SeriesLabelPosition::UpperRight,
            };
            line_panel(&rows_area[0], &axes, forces)?;
            // Valve commands.
            let commands = vec![
                ("boom".to_string(), colour(0), series(&|x| x.command.boom)),
                ("bucket".to_string(), colour(1), series(&|x| x.command.bucket)),
            ];
            let axes = Axes {
                caption: None,
                x: -1.0..t_max,
                y: -1.1..1.1,
                x_desc: "",
                y_desc: "valve command [-]",
                legend: SeriesLabelPosition::LowerRight,
            };
            line_panel(&rows_area[1], &axes, commands)?;
            // Normalised extensions.
            let (bucket_stroke, boom_stroke) = r.strokes;
            let extensions = vec![
                ("boom".to_string(), colour(0), series(&|x| x.readings.boom_extension_m / boom_stroke)),
                ("bucket".to_string(), colour(1), series(&|x| x.readings.bucket_extension_m / bucket_stroke)),
            ];
            let axes = Axes {
                caption: None,
                x: -1.0..t_max,
                y: 0.0..1.05,
                x_desc: "time from entry [s]",
                y_desc: "extension / stroke [-]",
                legend: SeriesLabelPosition::UpperLeft,
            };
            line_panel(&rows_area[2], &axes, extensions)?;
        }
        Ok(())
    }
}

/// Draws every figure of an experiment into `dir`; returns the files written.
pub fn plot_experiment(r: &ExperimentResult, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let id = &r.experiment.id;
    let mut files = render(&Scatter(r), &dir.join(format!("{id}_scatter")))?;
    files.extend(render(&Histograms(r), &dir.join(format!("{id}_histograms")))?);
    files.extend(render(&Traces(r), &dir.join(format!("{id}_traces")))?);
    Ok(files)
}
