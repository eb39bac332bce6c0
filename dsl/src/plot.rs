//! Plots: `plot(name, title)` collects lines, points, reference lines and heat-map
//! cells; `p.save()` draws it with plotters as `<name>.svg` and `<name>.png` in the
//! results folder. A heat map (`p.cells`) is coloured by the sign and size of its
//! values (red below zero, green at and above) and gets its zero line drawn: the
//! boundary, interpolated along each column of cells.

use std::sync::{Arc, OnceLock};

use plotters::coord::Shift;
use plotters::prelude::*;
use rhai::{Array, Dynamic, Engine};

use crate::call::{check_name, fail, number, outside_points, RhaiResultOf};
use crate::context::Context;
use crate::report::relative;

const SIZE: (u32, u32) = (1000, 650);
const FONT: &str = "sans-serif";

#[derive(Debug, Clone)]
enum Layer {
    Line {
        label: String,
        points: Vec<(f64, f64)>,
    },
    Points {
        label: String,
        points: Vec<(f64, f64)>,
    },
    HLine {
        label: String,
        y: f64,
    },
    VLine {
        label: String,
        x: f64,
    },
    Cells {
        label: String,
        xs: Vec<f64>,
        ys: Vec<f64>,
        z: Vec<Vec<Option<f64>>>,
    },
    /// Points marked in red: a regression's values outside its tube.
    Marks {
        label: String,
        points: Vec<(f64, f64)>,
    },
    /// A filled band between two curves over the same x (a regression tube).
    Band {
        label: String,
        lower: Vec<(f64, f64)>,
        upper: Vec<(f64, f64)>,
    },
}

/// A plot being put together (the script's `Plot`).
#[derive(Debug, Clone)]
pub struct PlotSpec {
    name: String,
    title: String,
    x_label: String,
    y_label: String,
    layers: Vec<Layer>,
}

fn values(list: &Array, what: &str) -> RhaiResultOf<Vec<Option<f64>>> {
    list.iter()
        .map(|v| {
            if v.is_unit() {
                Ok(None)
            } else {
                number(v, what).map(|x| x.is_finite().then_some(x))
            }
        })
        .collect()
}

fn finite(v: f64, what: &str) -> RhaiResultOf<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(fail(format!("{what} must be a finite number, not {v}")))
    }
}

/// Pairs of numbers; pairs with a missing value (a failed sweep point) are left out.
fn pairs(xs: &Array, ys: &Array) -> RhaiResultOf<Vec<(f64, f64)>> {
    if xs.len() != ys.len() {
        return Err(fail(format!(
            "{} xs and {} ys; give as many of each",
            xs.len(),
            ys.len()
        )));
    }
    let (xs, ys) = (values(xs, "an x value")?, values(ys, "a y value")?);
    Ok(xs
        .into_iter()
        .zip(ys)
        .filter_map(|(x, y)| Some((x?, y?)))
        .collect())
}

/// The edges of cells centred on `centres` (half-way between neighbours).
fn edges(centres: &[f64]) -> Vec<f64> {
    let n = centres.len();
    if n == 1 {
        return vec![centres[0] - 0.5, centres[0] + 0.5];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(centres[0] - (centres[1] - centres[0]) / 2.0);
    for w in centres.windows(2) {
        e.push((w[0] + w[1]) / 2.0);
    }
    e.push(centres[n - 1] + (centres[n - 1] - centres[n - 2]) / 2.0);
    e
}

/// Where each column of a heat map changes sign going up the rows (the first
/// change, interpolated linearly between the two cells around it).
fn zero_line(xs: &[f64], ys: &[f64], z: &[Vec<Option<f64>>]) -> Vec<(f64, f64)> {
    xs.iter()
        .enumerate()
        .filter_map(|(i, &x)| {
            let mut last: Option<(f64, f64)> = None;
            for (row, &y) in z.iter().zip(ys) {
                let Some(v) = row[i] else { continue };
                if let Some((y0, v0)) = last {
                    if (v0 < 0.0) != (v < 0.0) {
                        return Some((x, y0 + (y - y0) * (0.0 - v0) / (v - v0)));
                    }
                }
                last = Some((y, v));
            }
            None
        })
        .collect()
}

/// Red for negative values, green for positive, paler towards zero.
fn cell_colour(v: f64, scale: f64) -> RGBColor {
    let s = (v.abs() / scale).clamp(0.0, 1.0);
    let fade = |full: u8| (255.0 - (255.0 - f64::from(full)) * (0.25 + 0.75 * s)) as u8;
    if v < 0.0 {
        RGBColor(fade(200), fade(30), fade(30))
    } else {
        RGBColor(fade(30), fade(150), fade(60))
    }
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// The axis from `lo` to `hi` (the least and greatest values on it; infinite if it has
/// none), padded by 4 % of the span (or by 4 % of the value, at least 1, for a single
/// value). Refused if the axis cannot be drawn: its ends or its span not finite, or
/// too narrow to tell its ends apart (plotters would look for tick marks endlessly).
fn range(axis: &str, lo: f64, hi: f64, pad: bool) -> Result<std::ops::Range<f64>, String> {
    if lo > hi {
        // No value on this axis.
        return Ok(0.0..1.0);
    }
    let padding = match (pad, hi > lo) {
        (false, _) => 0.0,
        (true, true) => 0.04 * (hi - lo),
        (true, false) => 0.04 * lo.abs().max(1.0 / 0.04),
    };
    let (a, b) = (lo - padding, hi + padding);
    // Rounding: the span must hold a million distinguishable steps.
    let span = b - a;
    if !(span.is_finite() && span > 1e-6 * a.abs().max(b.abs()) && span > 0.0) {
        return Err(format!(
            "the {axis} axis would go from {lo:?} to {hi:?}: it cannot be drawn (its ends and its span must be finite numbers, and its ends distinguishable); leave out or rescale the values that make it so"
        ));
    }
    Ok(a..b)
}

impl PlotSpec {
    #[allow(clippy::type_complexity)]
    fn bounds(&self) -> Result<(std::ops::Range<f64>, std::ops::Range<f64>), String> {
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        let mut take = |x: Option<f64>, y: Option<f64>| {
            if let Some(x) = x {
                x0 = x0.min(x);
                x1 = x1.max(x);
            }
            if let Some(y) = y {
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        };
        let mut cells = false;
        for layer in &self.layers {
            match layer {
                Layer::Line { points, .. }
                | Layer::Points { points, .. }
                | Layer::Marks { points, .. } => {
                    points.iter().for_each(|&(x, y)| take(Some(x), Some(y)))
                }
                Layer::Band { lower, upper, .. } => lower
                    .iter()
                    .chain(upper)
                    .for_each(|&(x, y)| take(Some(x), Some(y))),
                Layer::HLine { y, .. } => take(None, Some(*y)),
                Layer::VLine { x, .. } => take(Some(*x), None),
                Layer::Cells { xs, ys, .. } => {
                    cells = true;
                    for x in edges(xs) {
                        take(Some(x), None);
                    }
                    for y in edges(ys) {
                        take(None, Some(y));
                    }
                }
            }
        }
        // Cells fill the plot to its edges: no padding.
        Ok((range("x", x0, x1, !cells)?, range("y", y0, y1, !cells)?))
    }

    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let (xr, yr) = self.bounds()?;
        let (x_lo, x_hi) = (xr.start, xr.end);
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, (FONT, 22))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(xr, yr)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 17))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(e)?;
        let mut colours = PALETTE.iter().cycle();
        for layer in &self.layers {
            match layer {
                Layer::Cells { label, xs, ys, z } => {
                    let scale = z
                        .iter()
                        .flatten()
                        .flatten()
                        .fold(0.0f64, |m, v| m.max(v.abs()))
                        .max(1e-300);
                    let (ex, ey) = (edges(xs), edges(ys));
                    let mut rects = Vec::new();
                    for (j, row) in z.iter().enumerate() {
                        for (i, v) in row.iter().enumerate() {
                            let colour = match v {
                                Some(v) => cell_colour(*v, scale).filled(),
                                None => RGBColor(200, 200, 200).filled(),
                            };
                            rects.push(Rectangle::new(
                                [(ex[i], ey[j]), (ex[i + 1], ey[j + 1])],
                                colour,
                            ));
                        }
                    }
                    chart.draw_series(rects).map_err(e)?;
                    for (text, colour) in [
                        (format!("{label} >= 0"), cell_colour(1.0, 1.0)),
                        (format!("{label} < 0"), cell_colour(-1.0, 1.0)),
                    ] {
                        chart
                            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
                            .map_err(e)?
                            .label(text)
                            .legend(move |(x, y)| {
                                Rectangle::new([(x, y - 6), (x + 16, y + 6)], colour.filled())
                            });
                    }
                    let line = zero_line(xs, ys, z);
                    if line.len() >= 2 {
                        chart
                            .draw_series(LineSeries::new(line, BLACK.stroke_width(3)))
                            .map_err(e)?
                            .label(format!("boundary ({label} = 0)"))
                            .legend(|(x, y)| {
                                PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(3))
                            });
                    }
                }
                Layer::Band {
                    label,
                    lower,
                    upper,
                } => {
                    let fill = RGBColor(160, 200, 240).mix(0.6);
                    let outline: Vec<(f64, f64)> =
                        upper.iter().chain(lower.iter().rev()).copied().collect();
                    chart
                        .draw_series(std::iter::once(Polygon::new(outline, fill.filled())))
                        .map_err(e)?
                        .label(label)
                        .legend(move |(x, y)| {
                            Rectangle::new([(x, y - 6), (x + 16, y + 6)], fill.filled())
                        });
                }
                Layer::Marks { label, points } => {
                    let c = RGBColor(200, 0, 0);
                    chart
                        .draw_series(points.iter().map(|&p| Cross::new(p, 3, c.stroke_width(1))))
                        .map_err(e)?
                        .label(label)
                        .legend(move |(x, y)| Cross::new((x + 10, y), 4, c.stroke_width(1)));
                }
                Layer::Line { label, points } => {
                    let c = *colours.next().unwrap_or(&BLACK);
                    chart
                        .draw_series(LineSeries::new(points.clone(), c.stroke_width(2)))
                        .map_err(e)?
                        .label(label)
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                        });
                }
                Layer::Points { label, points } => {
                    let c = *colours.next().unwrap_or(&BLACK);
                    chart
                        .draw_series(points.iter().map(|&p| Circle::new(p, 5, c.filled())))
                        .map_err(e)?
                        .label(label)
                        .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
                }
                Layer::HLine { label, y } => {
                    let c = RGBColor(90, 90, 90);
                    chart
                        .draw_series(LineSeries::new(
                            vec![(x_lo, *y), (x_hi, *y)],
                            c.stroke_width(1),
                        ))
                        .map_err(e)?
                        .label(label)
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
                }
                Layer::VLine { label, x } => {
                    let c = RGBColor(90, 90, 90);
                    let (lo, hi) = (chart.y_range().start, chart.y_range().end);
                    chart
                        .draw_series(LineSeries::new(vec![(*x, lo), (*x, hi)], c.stroke_width(1)))
                        .map_err(e)?
                        .label(label)
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
                }
            }
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(e)?;
        root.present().map_err(e)
    }
}

/// The font plotters draws text with, from the `dejavu` crate (no system fonts
/// needed).
fn font() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
            .map_err(|_| "the embedded DejaVu Sans font cannot be read".to_string())
    })
    .clone()
}

/// At most this many points of a curve drawn into a report page (every n-th, and
/// the last): the page stays small where a run has many rows.
const PAGE_POINTS: usize = 2000;

fn thinned(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let every = points.len().div_ceil(PAGE_POINTS).max(1);
    let mut out: Vec<(f64, f64)> = points.iter().step_by(every).copied().collect();
    if let Some(&last) = points.last() {
        if out.last() != Some(&last) {
            out.push(last);
        }
    }
    out
}

/// A changed series against its reference as SVG text, for `runner test --report`:
/// the tube filled, both curves, and the points outside the tube marked.
pub(crate) fn tube_svg(
    title: &str,
    column: &str,
    tube: &crate::baseline::TubePlot,
) -> Result<String, String> {
    font()?;
    let spec = PlotSpec {
        name: String::new(),
        title: title.to_string(),
        x_label: "time [s]".into(),
        y_label: column.to_string(),
        layers: vec![
            Layer::Band {
                label: format!("tube (±{:.3e} s, ±{:.3e})", tube.dt, tube.width),
                lower: thinned(&tube.lower),
                upper: thinned(&tube.upper),
            },
            Layer::Line {
                label: "reference".into(),
                points: thinned(&tube.reference),
            },
            Layer::Line {
                label: "this run".into(),
                points: thinned(&tube.run),
            },
            Layer::Marks {
                label: format!("outside the tube ({})", tube.outside.len()),
                points: thinned(&tube.outside),
            },
        ],
    };
    let mut svg = String::new();
    spec.draw(SVGBackend::with_string(&mut svg, (900, 420)).into_drawing_area())?;
    Ok(svg)
}

fn save(ctx: &Context, p: &PlotSpec) -> RhaiResultOf<Array> {
    outside_points("save")?;
    if p.layers.is_empty() {
        return Err(fail(format!(
            "plot {}: nothing to draw (add a line, points or cells)",
            p.name
        )));
    }
    ctx.claim("plot", &p.name)?;
    ctx.claim("file", &format!("{}.svg", p.name))?;
    ctx.claim("file", &format!("{}.png", p.name))?;
    font().map_err(fail)?;
    let svg = ctx
        .sandbox
        .writable(&format!("{}.svg", p.name))
        .map_err(fail)?;
    let png = ctx
        .sandbox
        .writable(&format!("{}.png", p.name))
        .map_err(fail)?;
    let in_plot = |e: String| fail(format!("plot {}: {e}", p.name));
    p.draw(SVGBackend::new(&svg, SIZE).into_drawing_area())
        .map_err(in_plot)?;
    p.draw(BitMapBackend::new(&png, SIZE).into_drawing_area())
        .map_err(in_plot)?;
    let mut out = Array::new();
    let mut report = ctx.report();
    for path in [svg, png] {
        let rel = relative(&path, &ctx.sandbox.results).display().to_string();
        report.files.push(rel.clone());
        out.push(rel.into());
    }
    Ok(out)
}

pub fn register(engine: &mut Engine, ctx: &Arc<Context>) {
    engine
        .register_type_with_name::<PlotSpec>("Plot")
        .register_fn(
            "plot",
            |name: &str, title: &str| -> RhaiResultOf<PlotSpec> {
                check_name("plot", name)?;
                Ok(PlotSpec {
                    name: name.to_string(),
                    title: title.to_string(),
                    x_label: String::new(),
                    y_label: String::new(),
                    layers: Vec::new(),
                })
            },
        )
        .register_fn("axes", |p: &mut PlotSpec, x: &str, y: &str| {
            p.x_label = x.to_string();
            p.y_label = y.to_string();
        })
        .register_fn(
            "line",
            |p: &mut PlotSpec, label: &str, xs: Array, ys: Array| -> RhaiResultOf<()> {
                let points = pairs(&xs, &ys)?;
                p.layers.push(Layer::Line {
                    label: label.to_string(),
                    points,
                });
                Ok(())
            },
        )
        .register_fn(
            "points",
            |p: &mut PlotSpec, label: &str, xs: Array, ys: Array| -> RhaiResultOf<()> {
                let points = pairs(&xs, &ys)?;
                p.layers.push(Layer::Points {
                    label: label.to_string(),
                    points,
                });
                Ok(())
            },
        )
        .register_fn(
            "hline",
            |p: &mut PlotSpec, label: &str, y: Dynamic| -> RhaiResultOf<()> {
                let y = finite(number(&y, "the line's y")?, "the line's y")?;
                p.layers.push(Layer::HLine {
                    label: label.to_string(),
                    y,
                });
                Ok(())
            },
        )
        .register_fn(
            "vline",
            |p: &mut PlotSpec, label: &str, x: Dynamic| -> RhaiResultOf<()> {
                let x = finite(number(&x, "the line's x")?, "the line's x")?;
                p.layers.push(Layer::VLine {
                    label: label.to_string(),
                    x,
                });
                Ok(())
            },
        )
        .register_fn(
            "cells",
            |p: &mut PlotSpec, label: &str, xs: Array, ys: Array, z: Array| -> RhaiResultOf<()> {
                let full = |v: Vec<Option<f64>>, what: &str| -> RhaiResultOf<Vec<f64>> {
                    v.into_iter()
                        .map(|x| {
                            x.ok_or_else(|| fail(format!("cells: every {what} must be a number")))
                        })
                        .collect()
                };
                let xs = full(values(&xs, "x")?, "x")?;
                let ys = full(values(&ys, "y")?, "y")?;
                if xs.is_empty() || ys.is_empty() {
                    return Err(fail("cells: xs and ys must not be empty"));
                }
                let increasing = |v: &[f64]| v.windows(2).all(|w| w[1] > w[0]);
                if !increasing(&xs) || !increasing(&ys) {
                    return Err(fail("cells: xs and ys must increase"));
                }
                if z.len() != ys.len() {
                    return Err(fail(format!(
                        "cells: z has {} rows; it needs one per y ({})",
                        z.len(),
                        ys.len()
                    )));
                }
                let z =
                    z.iter()
                        .enumerate()
                        .map(|(j, row)| {
                            let row = row.clone().try_cast::<Array>().ok_or_else(|| {
                                fail(format!("cells: row {j} of z is not an array"))
                            })?;
                            if row.len() != xs.len() {
                                return Err(fail(format!(
                                    "cells: row {j} of z has {} values; it needs one per x ({})",
                                    row.len(),
                                    xs.len()
                                )));
                            }
                            values(&row, "a z value")
                        })
                        .collect::<RhaiResultOf<Vec<_>>>()?;
                p.layers.push(Layer::Cells {
                    label: label.to_string(),
                    xs,
                    ys,
                    z,
                });
                Ok(())
            },
        );
    let c = ctx.clone();
    engine.register_fn("save", move |p: &mut PlotSpec| save(&c, p));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_edges_and_the_zero_line() {
        assert_eq!(edges(&[1.0, 2.0, 4.0]), [0.5, 1.5, 3.0, 5.0]);
        // Columns: x = 0 goes from -2 to +2 over y = 0..2 (zero at y = 1); x = 1 is
        // positive from the start (no crossing); x = 2 goes from +1 to -1 (zero at 0.5).
        let z = vec![
            vec![Some(-2.0), Some(1.0), Some(1.0)],
            vec![Some(0.0), Some(2.0), Some(-1.0)],
            vec![Some(2.0), Some(3.0), Some(-3.0)],
        ];
        let line = zero_line(&[0.0, 1.0, 2.0], &[0.0, 1.0, 2.0], &z);
        assert_eq!(line, [(0.0, 1.0), (2.0, 0.5)]);
    }

    #[test]
    fn axes_that_cannot_be_drawn_are_refused() {
        assert_eq!(range("x", 0.0, 10.0, true), Ok(-0.4..10.4));
        assert_eq!(range("x", 2.0, 2.0, true), Ok(1.0..3.0));
        assert_eq!(range("x", 0.0, 10.0, false), Ok(0.0..10.0));
        // No values: a unit axis.
        assert_eq!(
            range("x", f64::INFINITY, f64::NEG_INFINITY, true),
            Ok(0.0..1.0)
        );
        // hline(1e308) and hline(-1e308): the span is infinite.
        let e = range("y", -1e308, 1e308, true).unwrap_err();
        assert!(
            e.contains("the y axis would go from -1e308 to 1e308"),
            "{e}"
        );
        // Cells whose edges span up to 1e308, unpadded: infinite too.
        assert!(range("x", -0.5e308, 1.5e308, false).is_err());
        // Ends that rounding cannot tell apart.
        assert!(range("x", 1e300, 1e300 * (1.0 + 1e-15), false).is_err());
    }
}
