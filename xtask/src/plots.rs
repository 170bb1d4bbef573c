//! Histogram SVGs for the studies (plotters, SVG backend only).

use std::path::Path;

use anyhow::{Result, anyhow};
use plotters::prelude::*;

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Overlaid histograms, one per series, over a shared range of `bins` bins.
/// `log_x` bins log10 of the values (for times spanning decades).
pub fn histograms(
    out: &Path,
    title: &str,
    x_desc: &str,
    series: &[(String, Vec<f64>)],
    bins: usize,
    log_x: bool,
) -> Result<()> {
    let err = |e: &dyn std::fmt::Display| anyhow!("{}: {e}", out.display());
    let tf = |x: f64| if log_x { x.max(1e-9).log10() } else { x };
    let all: Vec<f64> = series
        .iter()
        .flat_map(|(_, v)| v.iter().copied().map(tf))
        .filter(|x| x.is_finite())
        .collect();
    let (mut lo, mut hi) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if !lo.is_finite() {
        lo = 0.0;
        hi = 1.0;
    }
    if hi - lo < 1e-9 {
        lo -= 0.5;
        hi += 0.5;
    }
    let width = (hi - lo) / bins as f64;
    let counts: Vec<Vec<usize>> = series
        .iter()
        .map(|(_, v)| {
            let mut c = vec![0usize; bins];
            for x in v.iter().copied().map(tf).filter(|x| x.is_finite()) {
                let k = (((x - lo) / width) as usize).min(bins - 1);
                c[k] += 1;
            }
            c
        })
        .collect();
    // Run counts are integers: an integer axis, a little above the tallest.
    let most = counts.iter().flatten().copied().max().unwrap_or(1).max(1);
    let top = (most + most.div_ceil(10)) as i32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1100, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        // The legend beside the chart, never over the bars.
        let (plot_area, legend_area) = root.split_horizontally(880);
        let mut chart = ChartBuilder::on(&plot_area)
            .caption(title, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(lo..hi, 0..top)
            .map_err(|e| err(&e))?;
        let xd = if log_x {
            format!("log10 {x_desc}")
        } else {
            x_desc.to_string()
        };
        chart
            .configure_mesh()
            .x_desc(xd)
            .y_desc("runs")
            .y_label_formatter(&|y| format!("{y}"))
            .draw()
            .map_err(|e| err(&e))?;
        let n = series.len().max(1) as f64;
        let mut legend = ChartBuilder::on(&legend_area)
            .margin_top(40)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)
            .map_err(|e| err(&e))?;
        for (i, ((name, _), c)) in series.iter().zip(&counts).enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let sub = width / n;
            chart
                .draw_series(c.iter().enumerate().filter(|(_, k)| **k > 0).map(|(b, k)| {
                    let x0 = lo + b as f64 * width + i as f64 * sub;
                    Rectangle::new([(x0, 0), (x0 + sub, *k as i32)], color.mix(0.8).filled())
                }))
                .map_err(|e| err(&e))?;
            legend
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(|e| err(&e))?
                .label(name.clone())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 12, y + 5)], color.filled())
                });
        }
        legend
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    std::fs::write(out, svg).map_err(|e| anyhow!("cannot write {}: {e}", out.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Run counts on an integer axis; the legend beside the bars, not on
    /// them.
    #[test]
    fn histogram_counts_are_integers_and_the_legend_is_outside() {
        let out = std::env::temp_dir().join(format!("kinoplan-hist-{}.svg", std::process::id()));
        let series = vec![
            ("fpp".to_string(), vec![1.0, 1.1, 1.2, 2.0, 2.5]),
            ("rrtstar".to_string(), vec![1.5, 1.6, 3.0]),
        ];
        histograms(&out, "t", "length (m)", &series, 5, false).unwrap();
        let svg = std::fs::read_to_string(&out).unwrap();
        let _ = std::fs::remove_file(&out);
        let texts: Vec<(f64, String)> = svg
            .split("<text")
            .skip(1)
            .map(|t| {
                let a = t.find("x=\"").unwrap() + 3;
                let x: f64 = t[a..a + t[a..].find('"').unwrap()].parse().unwrap();
                let body = t[t.find('>').unwrap() + 1..t.find("</text>").unwrap()].trim();
                (x, body.to_string())
            })
            .collect();
        // The y ticks (right-aligned numbers left of the plot) are integers.
        let y_ticks: Vec<&String> = svg
            .split("<text")
            .skip(1)
            .zip(&texts)
            .filter(|(t, (_, b))| t.contains("text-anchor=\"end\"") && b.parse::<f64>().is_ok())
            .map(|(_, (_, b))| b)
            .collect();
        assert!(y_ticks.len() >= 3, "{texts:?}");
        assert!(
            y_ticks.iter().all(|b| b.parse::<i64>().is_ok()),
            "{y_ticks:?}"
        );
        // Legend labels sit in the strip right of the 880 px plot area.
        for name in ["fpp", "rrtstar"] {
            let (x, _) = texts.iter().find(|(_, b)| b == name).unwrap();
            assert!(*x > 880.0, "{name} at x = {x}");
        }
    }
}
