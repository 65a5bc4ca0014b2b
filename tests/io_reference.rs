//! Tests of the output I/O utilities (`pedalopt::io`) and the experimental reference data
//! (`pedalopt::reference`).

mod support;

use std::collections::BTreeMap;
use std::f64::consts::{PI, TAU};
use std::path::{Path, PathBuf};
use support::scratch::Scratch;

use pedalopt::io::plot::LegendPosition;
use pedalopt::io::{
    Band, Figure, IoError, Panel, Series, Style, Table, read_csv, read_csv_str, read_json,
    render_svg, write_csv, write_json_pretty, write_svg,
};
use pedalopt::reference::{
    Channel, ChannelCurve, DEFAULT_FILE, RawColumn, ReferenceData, ReferenceError, ReferenceSet,
    SampledChannel,
};

// ---------------------------------------------------------------------------------------------
// CSV

#[test]
fn csv_round_trips_exactly_with_comments_and_non_finite_values() {
    let dir = Scratch::new("io-csv-roundtrip");
    let path = dir.join("series.csv");
    let theta: Vec<f64> = (0..5).map(|k| k as f64 * 90.0).collect();
    let torque = vec![1.0 / 3.0, -2.5e-7, 1e20, f64::NAN, 0.1 + 0.2];
    let mut t = Table::new();
    t.push_comment("pedalopt test run").unwrap();
    t.push_column("crank_deg", theta.clone()).unwrap();
    t.push_column("crank_torque", torque.clone()).unwrap();
    write_csv(&path, &t).unwrap();

    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(
        text,
        "# pedalopt test run\ncrank_deg,crank_torque\n0,0.3333333333333333\n90,-2.5e-7\n\
         180,1e20\n270,NaN\n360,0.30000000000000004\n"
    );

    let back = read_csv(&path).unwrap();
    assert_eq!(back.comments(), ["pedalopt test run"]);
    assert_eq!(back.names(), ["crank_deg", "crank_torque"]);
    assert_eq!(back.column("crank_deg").unwrap(), theta.as_slice());
    for (a, b) in back.column("crank_torque").unwrap().iter().zip(&torque) {
        assert_eq!(a.to_bits(), b.to_bits());
    }
}

#[test]
fn csv_check_finite_names_column_and_row() {
    let mut t = Table::new();
    t.push_column("a", vec![1.0, 2.0, 3.0]).unwrap();
    t.push_column("b", vec![1.0, f64::INFINITY, 3.0]).unwrap();
    let err = t.check_finite().unwrap_err();
    assert!(
        matches!(&err, IoError::NonFinite { column, row: 1, .. } if column == "b"),
        "{err}"
    );
    assert!(err.to_string().contains("`b`, row 1"), "{err}");
}

#[test]
fn csv_table_rejects_bad_columns() {
    let mut t = Table::new();
    t.push_column("a", vec![1.0, 2.0]).unwrap();
    assert!(t.push_column("a", vec![1.0, 2.0]).is_err(), "duplicate");
    assert!(t.push_column("b", vec![1.0]).is_err(), "length");
    assert!(t.push_column("c,d", vec![1.0, 2.0]).is_err(), "comma");
    assert!(t.push_column("", vec![1.0, 2.0]).is_err(), "empty");
    assert!(Table::new().to_csv_string().is_err(), "no columns");
}

#[test]
fn csv_reader_errors_name_missing_column_and_bad_row() {
    let text = "# c\r\nx,y\r\n1,2\r\n\r\n3,4\r\n";
    let t = read_csv_str(text, "warm.csv").unwrap();
    assert_eq!(t.column("y").unwrap(), [2.0, 4.0]);
    let err = t.column("z").unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("warm.csv") && msg.contains("`z`") && msg.contains("x, y"),
        "{msg}"
    );

    let err = read_csv_str("x,y\n1,2\n3,oops\n", "warm.csv").unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(&err, IoError::CsvParse { line: 3, column: Some(c), .. } if c == "y"),
        "{msg}"
    );
    assert!(
        msg.contains("line 3") && msg.contains("`y`") && msg.contains("oops"),
        "{msg}"
    );

    let err = read_csv_str("x,y\n1,2,3\n", "warm.csv").unwrap_err();
    assert!(err.to_string().contains("line 2"), "{err}");
    assert!(read_csv_str("# only a comment\n", "e.csv").is_err());
    let err = read_csv(Path::new("/nonexistent/dir/file.csv")).unwrap_err();
    assert!(
        err.to_string().contains("/nonexistent/dir/file.csv"),
        "{err}"
    );
}

// ---------------------------------------------------------------------------------------------
// JSON

#[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct Summary {
    criterion: String,
    mean_power: f64,
    work_per_muscle: BTreeMap<String, f64>,
}

#[test]
fn json_is_deterministic_pretty_with_trailing_newline_and_reads_back() {
    let dir = Scratch::new("io-json");
    let path = dir.join("summary.json");
    let mut work = BTreeMap::new();
    work.insert("VAST".to_owned(), 30.5);
    work.insert("GMAX".to_owned(), 20.25);
    let s = Summary {
        criterion: "ACT".into(),
        mean_power: 200.0,
        work_per_muscle: work,
    };
    write_json_pretty(&path, &s).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.ends_with("}\n") && !text.ends_with("\n\n"), "{text:?}");
    // Struct fields in declaration order, map keys sorted.
    let c = text.find("criterion").unwrap();
    let p = text.find("mean_power").unwrap();
    let g = text.find("GMAX").unwrap();
    let v = text.find("VAST").unwrap();
    assert!(c < p && p < g && g < v, "{text}");
    write_json_pretty(dir.join("again.json"), &s).unwrap();
    assert_eq!(
        text,
        std::fs::read_to_string(dir.join("again.json")).unwrap()
    );

    let back: Summary = read_json(&path).unwrap();
    assert_eq!(back, s);

    std::fs::write(dir.join("bad.json"), "{\"criterion\": 3}").unwrap();
    let err = read_json::<Summary>(dir.join("bad.json")).unwrap_err();
    assert!(err.to_string().contains("bad.json"), "{err}");
    let err = read_json::<Summary>(dir.join("missing.json")).unwrap_err();
    assert!(err.to_string().contains("missing.json"), "{err}");
}

// ---------------------------------------------------------------------------------------------
// SVG plots

/// The contents of the SVG's `<text>` elements, trimmed.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let start = t.find('>')? + 1;
            let end = t.find("</text>")?;
            Some(t[start..end].trim().to_owned())
        })
        .collect()
}

fn degrees() -> Vec<f64> {
    (0..=360).map(f64::from).collect()
}

#[test]
fn svg_figure_contains_titles_labels_legends_and_paths() {
    let dir = Scratch::new("io-svg");
    let path = dir.join("figure.svg");
    let x = degrees();
    let mean: Vec<f64> = x.iter().map(|d| 10.0 * d.to_radians().sin()).collect();
    let sd = vec![2.0; x.len()];
    let sim: Vec<f64> = x
        .iter()
        .map(|d| 9.0 * (d.to_radians() - 0.2).sin())
        .collect();
    let mut with_nan = sim.clone();
    with_nan[100] = f64::NAN;

    let torque = Panel::new("Crank torque", "torque [N m]")
        .with_band(Band::mean_sd(
            "reference ± 1 SD",
            x.clone(),
            &mean,
            &sd,
            1.0,
        ))
        .with_series(Series::new("simulation", x.clone(), with_nan).with_colour(1))
        .with_series(
            Series::new("shooting", x.clone(), mean.clone())
                .with_style(Style::Dashed)
                .with_colour(2),
        );
    let points = Panel::new("Pedal angle", "angle [deg]").with_series(
        Series::new(
            "samples",
            vec![0.0, 90.0, f64::NAN, 270.0],
            vec![1.0, 2.0, 3.0, 4.0],
        )
        .with_style(Style::Points),
    );
    let mut empty = Panel::new("No data yet", "value");
    empty.legend = LegendPosition::UpperLeft;
    let constant = Panel::new("Constant", "activation").with_series(Series::new(
        "GMAX",
        x.clone(),
        vec![0.01; x.len()],
    ));
    let all_nan = Panel::new("All missing", "x").with_series(Series::new(
        "nan",
        vec![1.0, 2.0],
        vec![f64::NAN, f64::NAN],
    ));
    let other_axis = Panel::new("Against time", "force [N]")
        .with_x_axis("time [s]", None, None)
        .with_series(Series::new(
            "F",
            vec![0.0, 0.25, 0.5, 0.75],
            vec![3.0, 1.0, 2.0, 3.0],
        ));
    let fig = Figure::new("pedalopt test figure")
        .with_columns(3)
        .with_panel(torque)
        .with_panel(points)
        .with_panel(empty)
        .with_panel(constant)
        .with_panel(all_nan)
        .with_panel(other_axis);
    write_svg(&path, &fig).unwrap();

    if let Ok(keep) = std::env::var("PEDALOPT_KEEP_SVG") {
        std::fs::copy(&path, keep).unwrap();
    }
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..80.min(svg.len())]);
    for text in [
        "pedalopt test figure",
        "Crank torque",
        "Pedal angle",
        "No data yet",
        "Constant",
        "torque [N m]",
        "crank angle [deg]",
        "time [s]",
        "reference ± 1 SD",
        "simulation",
        "shooting",
        "samples",
        "GMAX",
    ] {
        assert!(svg.contains(text), "missing {text:?}");
    }
    let texts = svg_texts(&svg);
    for tick in ["0", "90", "180", "270", "360"] {
        assert!(
            texts.iter().any(|t| t == tick),
            "no tick label {tick}: {texts:?}"
        );
    }
    assert!(
        svg.contains("<polyline") || svg.contains("<path"),
        "no lines"
    );
    assert!(svg.contains("<polygon"), "no band");
    assert!(svg.contains("<circle"), "no points");
    assert!(!svg.contains("NaN"), "NaN leaked into the SVG");
    // Same figure, same bytes.
    assert_eq!(svg, render_svg(&fig).unwrap());
}

#[test]
fn svg_rejects_mismatched_arrays_and_bad_ranges_without_panicking() {
    let bad = Figure::new("bad").with_panel(Panel::new("p", "y").with_series(Series::new(
        "s",
        vec![0.0, 1.0],
        vec![0.0],
    )));
    assert!(matches!(render_svg(&bad), Err(IoError::Plot(_))));
    let mut p = Panel::new("p", "y");
    p.y_range = Some((1.0, 1.0));
    assert!(render_svg(&Figure::new("r").with_panel(p)).is_err());
    // A figure without panels is still a valid (title-only) SVG.
    assert!(
        render_svg(&Figure::new("only a title"))
            .unwrap()
            .contains("only a title")
    );
    assert!(render_svg(&Figure::new("")).unwrap().starts_with("<svg"));
}

// ---------------------------------------------------------------------------------------------
// Reference data

const CRANK_LENGTH: f64 = 0.17;

fn reference_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(DEFAULT_FILE)
}

fn reference_text() -> String {
    std::fs::read_to_string(reference_path()).unwrap()
}

fn reference_set() -> ReferenceSet {
    ReferenceSet::load(reference_path(), CRANK_LENGTH).unwrap()
}

/// θ_k = k degrees, in radians.
fn theta_deg(k: f64) -> f64 {
    k.to_radians()
}

#[test]
fn reference_file_is_the_unaltered_raw_copy() {
    // Length and FNV-1a 64 of the shared file's bytes (data/reference/README.md).
    let bytes = std::fs::read(reference_path()).unwrap();
    assert_eq!(bytes.len(), 19_441);
    assert_eq!(
        pedalopt::io::result_dir::hash_bytes(&bytes),
        format!("fnv1a64:{:016x}", 0x20b5_08f4_9f7a_aa9f_u64),
        "the raw reference file was altered"
    );
}

#[test]
fn reference_loads_and_keeps_raw_numbers() {
    let data = ReferenceData::load(reference_path()).unwrap();
    assert_eq!(data.column(RawColumn::CrankDeg).len(), 361);
    assert!(data.comments()[0].contains("sangsoopark1739/pedaling_DC_OpenSim"));
    // Rows 0, 1 and 359, copied from the file's text.
    assert_eq!(data.column(RawColumn::ApForceMean)[0], 32.6544);
    assert_eq!(data.column(RawColumn::ApForceSd)[0], 15.7454);
    assert_eq!(data.column(RawColumn::VerticalForceMean)[1], -99.0257);
    assert_eq!(data.column(RawColumn::VerticalForceSd)[1], 36.8701);
    assert_eq!(data.column(RawColumn::PedalAngleMean)[359], 11.2883);
    assert_eq!(data.column(RawColumn::PedalAngleSd)[359], 6.1102);
    assert_eq!(data.column(RawColumn::PedalAngleSd)[360], 6.3608);
    // Every number in the file, parsed independently here, is the number stored.
    let text = reference_text();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').map(|f| f.parse().unwrap()).collect())
        .collect();
    for (j, col) in RawColumn::ALL.into_iter().enumerate() {
        let stored = data.column(col);
        for (row, values) in rows.iter().enumerate() {
            assert_eq!(
                stored[row].to_bits(),
                values[j].to_bits(),
                "{col:?} row {row}"
            );
        }
    }
}

/// Replaces data row `row` (0-based, after the header) by `f(line)`.
fn edit_row(text: &str, row: usize, f: impl Fn(&str) -> String) -> String {
    let mut seen = None;
    text.lines()
        .map(|l| {
            if l.starts_with('#') {
                return l.to_owned();
            }
            let index = seen.map_or(0, |s| s + 1);
            seen = Some(index);
            if index == row + 1 { f(l) } else { l.to_owned() }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn set_field(line: &str, field: usize, value: &str) -> String {
    let mut fields: Vec<&str> = line.split(',').collect();
    fields[field] = value;
    fields.join(",")
}

fn load_err(text: &str) -> String {
    let err = ReferenceData::from_csv_str(text, "edited.csv").unwrap_err();
    err.to_string()
}

#[test]
fn reference_validation_errors_name_row_and_column() {
    let text = reference_text();

    let msg = load_err(&edit_row(&text, 41, |l| set_field(l, 4, "NaN")));
    assert!(
        msg.contains("data row 41") && msg.contains("`VF_sd_N`") && msg.contains("finite"),
        "{msg}"
    );

    let msg = load_err(&edit_row(&text, 7, |l| set_field(l, 2, "0")));
    assert!(
        msg.contains("data row 7") && msg.contains("`APF_sd_N`") && msg.contains("> 0"),
        "{msg}"
    );

    let msg = load_err(&edit_row(&text, 100, |l| set_field(l, 0, "100.5")));
    assert!(
        msg.contains("data row 100") && msg.contains("`crank_deg`"),
        "{msg}"
    );

    let msg = load_err(&edit_row(&text, 360, |l| set_field(l, 5, "11.0159")));
    assert!(
        msg.contains("data row 360")
            && msg.contains("`PedalAng_mean_deg`")
            && msg.contains("periodic"),
        "{msg}"
    );

    let msg = load_err(&edit_row(&text, 12, |l| set_field(l, 3, "x")));
    assert!(
        msg.contains("edited.csv") && msg.contains("`VF_mean_N`") && msg.contains("line"),
        "{msg}"
    );

    let truncated: String = text
        .lines()
        .take(text.lines().count() - 1)
        .collect::<Vec<_>>()
        .join("\n");
    let msg = load_err(&truncated);
    assert!(msg.contains("361") && msg.contains("360"), "{msg}");

    let renamed = text.replace("APF_sd_N", "APF_std_N");
    let err = ReferenceData::from_csv_str(&renamed, "edited.csv").unwrap_err();
    assert!(matches!(
        err,
        ReferenceError::Io(IoError::MissingColumn { .. })
    ));
    assert!(err.to_string().contains("`APF_sd_N`"), "{err}");

    let err = ReferenceData::load("/nonexistent/ref.csv").unwrap_err();
    assert!(err.to_string().contains("/nonexistent/ref.csv"), "{err}");
}

fn check_close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol * (1.0 + want.abs()),
        "{what}: got {got}, want {want}"
    );
}

#[test]
fn splines_reproduce_the_data_points_and_wrap_periodically() {
    let set = reference_set();
    let data = set.data();
    for (channel, raw) in [
        (Channel::PedalForceX, RawColumn::ApForceMean),
        (Channel::PedalForceY, RawColumn::VerticalForceMean),
        (Channel::PedalAngle, RawColumn::PedalAngleMean),
    ] {
        let curve = set.channel(channel);
        let sd_raw = match raw {
            RawColumn::ApForceMean => RawColumn::ApForceSd,
            RawColumn::VerticalForceMean => RawColumn::VerticalForceSd,
            _ => RawColumn::PedalAngleSd,
        };
        for k in 0..=360 {
            let th = theta_deg(k as f64);
            // All 361 rows, including 360 deg = 0 deg, to rounding.
            for shift in [0.0, TAU, -TAU, 5.0 * TAU] {
                check_close(
                    channel.name(),
                    curve.mean(th + shift).value,
                    data.column(raw)[k],
                    1e-12,
                );
                check_close(
                    channel.name(),
                    curve.sd(th + shift).value,
                    data.column(sd_raw)[k],
                    1e-12,
                );
            }
        }
    }
}

/// The derivatives of a curve's mean and SD against central finite differences, at angles
/// spread over several revolutions (negative ones too) and between and at the data points.
fn check_derivatives(curve: &ChannelCurve) {
    let h = 1e-6;
    for i in 0..400 {
        let th = -2.0 * TAU + i as f64 * 0.0791;
        for part in ["mean", "sd"] {
            let f = |t: f64| {
                if part == "mean" {
                    curve.mean(t)
                } else {
                    curve.sd(t)
                }
            };
            let e = f(th);
            let d1_fd = (f(th + h).value - f(th - h).value) / (2.0 * h);
            let d2_fd = (f(th + h).d1 - f(th - h).d1) / (2.0 * h);
            let scale1 = 1.0 + e.d1.abs() + e.value.abs();
            let scale2 = 1.0 + e.d2.abs() + e.d1.abs();
            assert!(
                (d1_fd - e.d1).abs() <= 1e-6 * scale1,
                "{} {part} d1 at {th}: fd {d1_fd} analytic {}",
                curve.name(),
                e.d1
            );
            assert!(
                (d2_fd - e.d2).abs() <= 1e-4 * scale2,
                "{} {part} d2 at {th}: fd {d2_fd} analytic {}",
                curve.name(),
                e.d2
            );
        }
    }
}

#[test]
fn spline_derivatives_match_central_finite_differences() {
    let mut set = reference_set();
    set.add_sampled(SampledChannel {
        name: "test_sampled".into(),
        unit: "N m".into(),
        mean: (0..36)
            .map(|k| (k as f64 * 10.0).to_radians().cos() * 20.0)
            .collect(),
        sd: vec![3.0; 36],
        derived: "test only".into(),
    })
    .unwrap();
    for curve in set.curves() {
        check_derivatives(curve);
    }
}

#[test]
fn derived_channels_follow_the_conventions_at_the_data_angles() {
    let set = reference_set();
    let d = set.data();
    let fx = d.column(RawColumn::ApForceMean);
    let fy = d.column(RawColumn::VerticalForceMean);
    let sx = d.column(RawColumn::ApForceSd);
    let sy = d.column(RawColumn::VerticalForceSd);
    let pa = d.column(RawColumn::PedalAngleMean);
    let spa = d.column(RawColumn::PedalAngleSd);
    let tan = set.channel(Channel::TangentialForce);
    let rad = set.channel(Channel::RadialForce);
    let torque = set.channel(Channel::CrankTorque);
    let foot = set.channel(Channel::FootAngle);
    for k in 0..360 {
        let th = theta_deg(k as f64);
        let (s, c) = th.sin_cos();
        check_close("F_tan", tan.mean(th).value, fx[k] * c - fy[k] * s, 1e-12);
        check_close("F_rad", rad.mean(th).value, fx[k] * s + fy[k] * c, 1e-12);
        check_close(
            "SD_tan",
            tan.sd(th).value,
            ((c * sx[k]).powi(2) + (s * sy[k]).powi(2)).sqrt(),
            1e-12,
        );
        check_close(
            "SD_rad",
            rad.sd(th).value,
            ((s * sx[k]).powi(2) + (c * sy[k]).powi(2)).sqrt(),
            1e-12,
        );
        check_close(
            "torque",
            torque.mean(th).value,
            CRANK_LENGTH * tan.mean(th).value,
            1e-12,
        );
        check_close(
            "torque SD",
            torque.sd(th).value,
            CRANK_LENGTH * tan.sd(th).value,
            1e-12,
        );
        check_close("foot", foot.mean(th).value, pa[k] + 13.0, 1e-12);
        check_close("foot SD", foot.sd(th).value, spa[k], 1e-12);
    }
    // At TDC the tangential force is the AP force; at 90 deg it is minus the vertical force
    // (pushing down drives the crank forward).
    check_close("F_tan(0)", tan.mean(0.0).value, 32.6544, 1e-12);
    check_close("SD_tan(0)", tan.sd(0.0).value, 15.7454, 1e-12);
    check_close("F_tan(90)", tan.mean(PI / 2.0).value, -fy[90], 1e-12);
    check_close("SD_tan(90)", tan.sd(PI / 2.0).value, sy[90], 1e-12);
    check_close("F_rad(0)", rad.mean(0.0).value, fy[0], 1e-12);
    // The table in SOURCES.md §6a: F_tan at 105 deg = 232.2 N, at 255 deg = -47.0 N.
    check_close("F_tan(105)", tan.mean(theta_deg(105.0)).value, 232.2, 2e-4);
    check_close("F_tan(255)", tan.mean(theta_deg(255.0)).value, -47.0, 2e-3);
}

#[test]
fn channels_are_marked_raw_or_derived_with_their_sd_assumption() {
    let set = reference_set();
    for channel in Channel::ALL {
        let curve = set.channel(channel);
        assert_eq!(curve.name(), channel.name());
        assert_eq!(Channel::from_name(channel.name()), Some(channel));
        assert_eq!(
            curve.derived().is_some(),
            channel.is_derived(),
            "{channel:?}"
        );
        assert!(curve.source().contains("Park & Caldwell"));
        if let Some(text) = curve.derived() {
            assert!(
                text.starts_with("derived:") && text.contains("SD"),
                "{text}"
            );
        }
    }
    for channel in [
        Channel::TangentialForce,
        Channel::RadialForce,
        Channel::CrankTorque,
    ] {
        let text = set.channel(channel).derived().unwrap();
        assert!(
            text.contains("UNCORRELATED") && text.contains("do not give"),
            "{text}"
        );
    }
    assert!(
        set.channel(Channel::CrankTorque)
            .derived()
            .unwrap()
            .contains("0.17 m")
    );
    assert!(
        set.channel(Channel::FootAngle)
            .derived()
            .unwrap()
            .contains("+ 13 deg")
    );
    assert_eq!(set.channel(Channel::CrankTorque).unit(), "N m");
    assert_eq!(set.channel(Channel::FootAngle).unit(), "deg");
    assert!(matches!(
        ReferenceSet::new(set.data().clone(), 0.0),
        Err(ReferenceError::BadCrankLength(_))
    ));
}

/// SOURCES.md §6a computed these independently from the same CSV (r = 0.17 m, global-frame
/// forces): mean one-leg crank torque 10.80 N m, peak 39.5 N m at 103 deg, minimum -8.0 N m,
/// and 181 W for two legs if the cadence were 80 rpm. Here they come out of the spline: the
/// cycle mean is exactly the mean of the 360 distinct samples (a property of periodic cubic
/// splines), and the peak is the spline's true maximum, which lies between data points. So
/// they agree with the sample-based figures to the precision SOURCES.md quotes.
#[test]
fn crank_torque_mean_10_80_nm_peak_39_5_nm_near_103_deg_power_181_w_at_80_rpm() {
    let set = reference_set();
    let torque = set.channel(Channel::CrankTorque);
    let mean = torque.mean_spline().mean();
    let (peak_theta, peak) = torque.mean_spline().max();
    let (min_theta, min) = torque.mean_spline().min();
    let omega_80rpm = 80.0 * TAU / 60.0;
    let power_two_legs = 2.0 * mean * omega_80rpm;
    let mean_tan = set.channel(Channel::TangentialForce).mean_spline().mean();
    println!(
        "mean F_tan {mean_tan:.4} N; mean one-leg torque {mean:.4} N m; peak {peak:.4} N m at \
         {:.2} deg; min {min:.4} N m at {:.2} deg; two legs at 80 rpm {power_two_legs:.2} W",
        peak_theta.to_degrees(),
        min_theta.to_degrees()
    );
    assert!((mean - 10.80).abs() < 0.005, "mean torque {mean}");
    assert!((mean - CRANK_LENGTH * mean_tan).abs() < 1e-12);
    assert!((peak - 39.5).abs() < 0.05, "peak torque {peak}");
    assert!(
        (peak_theta.to_degrees() - 103.0).abs() < 1.0,
        "peak at {peak_theta}"
    );
    assert!((min - -8.0).abs() < 0.05, "min torque {min}");
    assert!(
        (power_two_legs - 181.0).abs() < 0.5,
        "power {power_two_legs}"
    );
    // The mean of the 360 distinct samples, computed directly.
    let direct: f64 = torque.mean_spline().samples().iter().sum::<f64>() / 360.0;
    assert!((mean - direct).abs() < 1e-12);
}

#[test]
fn rmsd_in_sd_units_is_zero_on_the_mean_and_k_at_mean_plus_k_sd() {
    let set = reference_set();
    // Simulation samples off the data grid: 100 uniform angles, over a shifted revolution.
    let theta: Vec<f64> = (0..100)
        .map(|i| -PI + i as f64 * TAU / 100.0 + 0.013)
        .collect();
    for channel in Channel::ALL {
        let curve = set.channel(channel);
        let at_mean: Vec<f64> = theta.iter().map(|&t| curve.mean(t).value).collect();
        let r0 = set.rmsd_in_sd_units(&theta, &at_mean, channel).unwrap();
        assert!(r0 < 1e-12, "{channel:?}: {r0}");
        for k in [1.0, 2.5] {
            let shifted: Vec<f64> = theta
                .iter()
                .enumerate()
                .map(|(i, &t)| {
                    let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                    curve.mean(t).value + sign * k * curve.sd(t).value
                })
                .collect();
            let r = set.rmsd_in_sd_units(&theta, &shifted, channel).unwrap();
            assert!((r - k).abs() < 1e-12, "{channel:?}: {r}");
        }
    }
    let curve = set.channel(Channel::CrankTorque);
    assert!(matches!(
        set.rmsd_in_sd_units(&theta, &theta[..10], Channel::CrankTorque),
        Err(ReferenceError::LengthMismatch {
            theta: 100,
            values: 10,
            ..
        })
    ));
    assert!(curve.rmsd_in_sd_units(&[], &[]).is_err());
    let err = curve
        .rmsd_in_sd_units(&[0.0, 1.0], &[1.0, f64::NAN])
        .unwrap_err();
    assert!(err.to_string().contains("sample 1"), "{err}");
}

#[test]
fn added_sampled_channels_carry_their_own_provenance() {
    let mut set = reference_set();
    let n = 360;
    let mean: Vec<f64> = (0..n)
        .map(|k| 30.0 * (k as f64).to_radians().sin())
        .collect();
    let sd = vec![8.0; n];
    let curve = set
        .add_sampled(SampledChannel {
            name: "knee_moment".into(),
            unit: "N m".into(),
            mean: mean.clone(),
            sd: sd.clone(),
            derived: "derived: inverse dynamics through the standard model (test values)".into(),
        })
        .unwrap();
    assert_eq!(
        curve.derived(),
        Some("derived: inverse dynamics through the standard model (test values)")
    );
    assert!(curve.source().contains("Park & Caldwell"));
    let knee = set.get("knee_moment").unwrap();
    check_close("knee at 90", knee.mean(PI / 2.0).value, 30.0, 1e-12);
    assert_eq!(set.curves().count(), Channel::ALL.len() + 1);
    assert_eq!(set.get("crank_torque").unwrap().name(), "crank_torque");

    let again = |name: &str, derived: &str, sd: Vec<f64>| SampledChannel {
        name: name.into(),
        unit: "N m".into(),
        mean: mean.clone(),
        sd,
        derived: derived.into(),
    };
    assert!(
        set.add_sampled(again("knee_moment", "x", sd.clone()))
            .is_err(),
        "duplicate"
    );
    assert!(
        set.add_sampled(again("crank_torque", "x", sd.clone()))
            .is_err(),
        "built-in name"
    );
    assert!(
        set.add_sampled(again("hip_moment", " ", sd.clone()))
            .is_err(),
        "no provenance"
    );
    let mut bad_sd = sd.clone();
    bad_sd[5] = 0.0;
    let err = set
        .add_sampled(again("hip_moment", "x", bad_sd))
        .unwrap_err();
    assert!(err.to_string().contains("SD sample 5"), "{err}");
    assert!(
        set.add_sampled(again("hip_moment", "x", vec![1.0; 10]))
            .is_err(),
        "lengths"
    );
}

/// The reference channels plotted as mean ± SD bands: the figure a researcher looks at first.
#[test]
fn reference_figure_renders() {
    let set = reference_set();
    let deg: Vec<f64> = (0..=360).map(f64::from).collect();
    let mut fig = Figure::new("Park & Caldwell reference (mean ± 1 SD)").with_columns(2);
    for (i, channel) in Channel::ALL.into_iter().enumerate() {
        let curve = set.channel(channel);
        let mean: Vec<f64> = deg
            .iter()
            .map(|d| curve.mean(d.to_radians()).value)
            .collect();
        let sd: Vec<f64> = deg.iter().map(|d| curve.sd(d.to_radians()).value).collect();
        let kind = if channel.is_derived() {
            "derived"
        } else {
            "raw"
        };
        fig.panels.push(
            Panel::new(
                format!("{} ({kind})", channel.name()),
                format!("[{}]", channel.unit()),
            )
            .with_band(Band::mean_sd("± 1 SD", deg.clone(), &mean, &sd, 1.0))
            .with_series(Series::new("mean", deg.clone(), mean).with_colour(i % 6)),
        );
    }
    let svg = render_svg(&fig).unwrap();
    assert!(svg.contains("crank_torque (derived)") && svg.contains("<polygon"));
    if let Ok(keep) = std::env::var("PEDALOPT_KEEP_REFERENCE_SVG") {
        std::fs::write(keep, &svg).unwrap();
    }
}
