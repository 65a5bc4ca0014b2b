//! Horizontal bar charts (ranked values with their labels), e.g. the largest elasticities of
//! `pedalopt sensitivity`: one panel per group, bars drawn from zero, largest first.

use plotters::prelude::*;

use super::{FONT, IoError, plot_err};

/// One panel: a title, an axis label and (label, value) bars in drawing order (top first).
#[derive(Debug, Clone, PartialEq)]
pub struct BarPanel {
    pub title: String,
    pub x_label: String,
    pub bars: Vec<(String, f64)>,
}

const ROW_HEIGHT: u32 = 22;
const LABEL_WIDTH: u32 = 260;
const WIDTH: u32 = 900;

/// Renders the panels one below the other to SVG text. Non-finite values are errors.
pub fn render_bar_chart(title: &str, panels: &[BarPanel]) -> Result<String, IoError> {
    for p in panels {
        if let Some((l, v)) = p.bars.iter().find(|(_, v)| !v.is_finite()) {
            return Err(IoError::Plot(format!(
                "bar {l:?} of panel {:?} is not finite ({v})",
                p.title
            )));
        }
    }
    let heights: Vec<u32> = panels
        .iter()
        .map(|p| 90 + ROW_HEIGHT * p.bars.len().max(1) as u32)
        .collect();
    let title_h = 40;
    let height = title_h + heights.iter().sum::<u32>();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height.max(1))).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let body = root.titled(title, (FONT, 24)).map_err(plot_err)?;
        let mut rest = body;
        for (p, &h) in panels.iter().zip(&heights) {
            let (area, below) = rest.split_vertically(h);
            rest = below;
            let lo = p.bars.iter().map(|b| b.1).fold(0.0f64, f64::min);
            let hi = p.bars.iter().map(|b| b.1).fold(0.0f64, f64::max);
            let pad = 0.08 * (hi - lo).max(1e-12);
            let (lo, hi) = (
                if lo < 0.0 { lo - pad } else { 0.0 },
                if hi > 0.0 { hi + pad } else { 0.0 },
            );
            let (lo, hi) = if lo == hi { (-1.0, 1.0) } else { (lo, hi) };
            let n = p.bars.len().max(1) as i32;
            let mut chart = ChartBuilder::on(&area)
                .caption(&p.title, (FONT, 18))
                .margin(8)
                .margin_right(24)
                .x_label_area_size(36)
                .y_label_area_size(LABEL_WIDTH)
                .build_cartesian_2d(lo..hi, (0..n).into_segmented())
                .map_err(plot_err)?;
            let labels: Vec<String> = p.bars.iter().map(|b| b.0.clone()).collect();
            // Bar k (top first) sits in segment n − 1 − k.
            chart
                .configure_mesh()
                .disable_y_mesh()
                .x_desc(p.x_label.as_str())
                .y_labels(p.bars.len().max(1))
                .y_label_formatter(&|y: &SegmentValue<i32>| match y {
                    SegmentValue::CenterOf(s) => labels
                        .get((n - 1 - s) as usize)
                        .cloned()
                        .unwrap_or_default(),
                    _ => String::new(),
                })
                .label_style((FONT, 13))
                .draw()
                .map_err(plot_err)?;
            chart
                .draw_series(p.bars.iter().enumerate().map(|(k, (_, v))| {
                    let s = n - 1 - k as i32;
                    let colour = if *v >= 0.0 {
                        RGBColor(31, 119, 180)
                    } else {
                        RGBColor(214, 39, 40)
                    };
                    let mut r = Rectangle::new(
                        [
                            (0.0, SegmentValue::Exact(s)),
                            (*v, SegmentValue::Exact(s + 1)),
                        ],
                        colour.filled(),
                    );
                    r.set_margin(3, 3, 0, 0);
                    r
                }))
                .map_err(plot_err)?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bars_render_with_their_labels_and_refuse_non_finite_values() {
        let panel = BarPanel {
            title: "elasticity of metabolic".into(),
            x_label: "(p/m) dm/dp".into(),
            bars: vec![
                ("GMAX.max_force".into(), 0.31),
                ("crank_length".into(), -0.12),
            ],
        };
        let svg = render_bar_chart("sensitivities", std::slice::from_ref(&panel)).unwrap();
        assert!(svg.contains("GMAX.max_force"), "label missing");
        assert!(svg.contains("crank_length"), "label missing");
        assert!(svg.contains("<rect"), "no bars");
        let mut bad = panel;
        bad.bars[0].1 = f64::NAN;
        let e = render_bar_chart("x", &[bad]).unwrap_err();
        assert!(e.to_string().contains("GMAX.max_force"), "{e}");
    }
}
