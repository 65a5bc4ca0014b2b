use super::*;

#[test]
fn ticks_every_90_degrees() {
    let (t, step) = ticks((0.0, 360.0), Some(90.0));
    assert_eq!(t, vec![0.0, 90.0, 180.0, 270.0, 360.0]);
    assert_eq!(decimals_for(step), 0);
    assert_eq!(tick_label(180.0, TickFormat::Fixed(0)), "180");
}

#[test]
fn automatic_ticks_are_round() {
    let (t, step) = ticks((-0.3, 1.7), None);
    assert_eq!(step, 0.5);
    assert_eq!(t, vec![0.0, 0.5, 1.0, 1.5]);
    assert_eq!(decimals_for(2.5), 1);
    assert_eq!(tick_label(-1e-17, TickFormat::Fixed(1)), "0.0");
    assert_eq!(
        TickFormat::for_axis((0.0, 1e-5), 2e-6),
        TickFormat::Exponent
    );
    assert_eq!(tick_label(2e-6, TickFormat::Exponent), "2.000e-6");
}

#[test]
fn ranges_survive_degenerate_data() {
    assert_eq!(fit_range([].into_iter(), 0.05), (0.0, 1.0));
    assert_eq!(fit_range([f64::NAN].into_iter(), 0.05), (0.0, 1.0));
    assert_eq!(fit_range([0.0, 0.0].into_iter(), 0.05), (-1.0, 1.0));
    let (lo, hi) = fit_range([5.0, 5.0, f64::NAN].into_iter(), 0.05);
    assert!(lo < 5.0 && hi > 5.0);
}

#[test]
fn lines_break_at_nan_and_clip_to_the_box() {
    let pts = [
        (0.0, 0.0),
        (1.0, 1.0),
        (2.0, f64::NAN),
        (3.0, 1.0),
        (4.0, 3.0),
    ];
    let runs = clipped_runs(&pts, (0.0, 4.0), (0.0, 2.0));
    assert_eq!(runs.len(), 2);
    assert_eq!(runs[0], vec![(0.0, 0.0), (1.0, 1.0)]);
    assert_eq!(runs[1], vec![(3.0, 1.0), (3.5, 2.0)]);
}

#[test]
fn equal_aspect_widens_one_range_to_equal_scales() {
    // 0.9 m over 400 px against 0.8 m over 200 px: y is the denser axis, so x widens.
    let (x, y) = equal_aspect_ranges((-0.45, 0.45), (-0.45, 0.35), 400.0, 200.0);
    assert_eq!(y, (-0.45, 0.35));
    let (ux, uy) = ((x.1 - x.0) / 400.0, (y.1 - y.0) / 200.0);
    assert!(
        (ux - uy).abs() < 1e-15 && (x.0 + x.1).abs() < 1e-15,
        "{x:?}"
    );
    // And the other way round.
    let (x, y) = equal_aspect_ranges((0.0, 4.0), (0.0, 1.0), 100.0, 100.0);
    assert_eq!((x, y), ((0.0, 4.0), (-1.5, 2.5)));
}

#[test]
fn legend_entries_wrap_to_the_panel_width() {
    let e = |n: &str| (n.to_string(), Mark::Line(Style::Solid, 0));
    let entries = vec![
        e("reference mean ± SD"),
        e("right"),
        e("left (at its own crank angle)"),
    ];
    let wide = legend_rows(&entries, 2000);
    assert_eq!(wide.len(), 1);
    let narrow = legend_rows(&entries, 300);
    assert!(narrow.len() >= 2, "{narrow:?}");
    // Within a row, entries do not overlap and none starts beyond the width.
    for row in &narrow {
        for w in row.windows(2) {
            let text = entries[w[0].0].0.chars().count() as f64 * LEGEND_CHAR_PX;
            assert!(w[1].1 as f64 >= w[0].1 as f64 + LEGEND_MARK_PX as f64 + text);
        }
    }
}

#[test]
fn legends_go_below_by_default_and_out_of_the_plot() {
    let panel = Panel::new("p", "y")
        .with_series(Series::new("a line", vec![0.0, 360.0], vec![0.0, 1.0]))
        .with_band(Band::new(
            "a band",
            vec![0.0, 360.0],
            vec![-1.0, 0.0],
            vec![1.0, 2.0],
        ));
    assert_eq!(panel.legend, LegendPosition::Below);
    let svg = render_svg(&Figure::new("f").with_caption("a caption").with_panel(panel)).unwrap();
    assert!(svg.contains("a line") && svg.contains("a band") && svg.contains("a caption"));
    // No legend box (the in-plot legend's translucent white background) is drawn; the
    // same panel with an in-plot legend has one.
    let in_plot_marker = "opacity=\"0.85\"";
    assert!(
        !svg.contains(in_plot_marker),
        "in-plot legend background found"
    );
    let mut inside =
        Panel::new("p", "y").with_series(Series::new("a line", vec![0.0, 360.0], vec![0.0, 1.0]));
    inside.legend = LegendPosition::UpperRight;
    let svg = render_svg(&Figure::new("f").with_panel(inside)).unwrap();
    assert!(svg.contains(in_plot_marker));
}
