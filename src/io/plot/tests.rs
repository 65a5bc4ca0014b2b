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
