//! `cargo run --release --example path_fit_order -- <geometry.toml> <opensim_name> <order>
//! <hip_lo> <hip_hi> <knee_lo> <knee_hi> <ankle_lo> <ankle_hi>`
//!
//! Measurement aid, not part of the model pipeline: fits the separable polynomial
//! `L = a0 + Σ_j Σ_{k=1..order} c_jk θ_j^k` of any order to one path's exact lengths and moment
//! arms on a 1-degree grid of its crossed joints over the given ranges [deg] (same weights and
//! column-equilibrated SVD least squares as `pedalopt fit-paths`, which is fixed at order 4,
//! SPEC §3), and prints the RMS and maximum errors. With order 4 and the model's `[path_fit]`
//! ranges it reproduces the `fit-paths` numbers.

use nalgebra::{DMatrix, DVector};
use pedalopt::pathfit::{Geometry, JointAngles};
use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() != 9 {
        eprintln!(
            "usage: path_fit_order <geometry.toml> <opensim_name> <order> <hip_lo> <hip_hi> <knee_lo> <knee_hi> <ankle_lo> <ankle_hi>"
        );
        return ExitCode::FAILURE;
    }
    let g = match Geometry::load(Path::new(&args[0])) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let Some(m) = g.muscle(&args[1]) else {
        eprintln!("error: no muscle `{}`", args[1]);
        return ExitCode::FAILURE;
    };
    let (Ok(order), Ok(r)) = (
        args[2].parse::<usize>(),
        args[3..]
            .iter()
            .map(|s| s.parse::<f64>())
            .collect::<Result<Vec<f64>, _>>(),
    ) else {
        eprintln!("error: bad number");
        return ExitCode::FAILURE;
    };
    let joints = g.crossed_joints(m);
    let range = |j: usize| [r[2 * j], r[2 * j + 1]];
    // Tensor grid, 1 degree, ends included.
    let mut points = vec![JointAngles::default()];
    for &j in &joints {
        let [lo, hi] = range(j as usize);
        let n = (hi - lo).round() as usize;
        points = points
            .iter()
            .flat_map(|q| {
                (0..=n).map(move |i| {
                    let mut q = *q;
                    q.set(j, (lo + i as f64).to_radians());
                    q
                })
            })
            .collect();
    }
    let exact: Vec<(f64, Vec<f64>)> = points
        .iter()
        .map(|q| {
            let r = joints.iter().map(|&j| g.moment_arm(m, q, j)).collect();
            (g.length(m, q), r)
        })
        .collect();
    let cols = 1 + order * joints.len();
    let rows = points.len() * (1 + joints.len());
    let mut a = DMatrix::<f64>::zeros(rows, cols);
    let mut b = DVector::<f64>::zeros(rows);
    let mut row = 0;
    for (q, (l, r)) in points.iter().zip(&exact) {
        a[(row, 0)] = 1.0;
        for (ji, &j) in joints.iter().enumerate() {
            for k in 1..=order {
                a[(row, 1 + order * ji + k - 1)] = q.get(j).powi(k as i32);
            }
        }
        b[row] = *l;
        row += 1;
        for (ji, &j) in joints.iter().enumerate() {
            for k in 1..=order {
                a[(row, 1 + order * ji + k - 1)] = -(k as f64) * q.get(j).powi(k as i32 - 1);
            }
            b[row] = r[ji];
            row += 1;
        }
    }
    let scale: Vec<f64> = (0..cols).map(|c| 1.0 / a.column(c).norm()).collect();
    for (c, s) in scale.iter().enumerate() {
        a.column_mut(c).scale_mut(*s);
    }
    let svd = a.clone().svd(true, true);
    let Ok(x) = svd.solve(&b, 1e-14) else {
        eprintln!("error: SVD solve failed");
        return ExitCode::FAILURE;
    };
    let x: Vec<f64> = x.iter().zip(&scale).map(|(v, s)| v * s).collect();
    let poly = |q: &JointAngles| {
        let mut l = x[0];
        let mut r = vec![0.0; joints.len()];
        for (ji, &j) in joints.iter().enumerate() {
            for k in 1..=order {
                let c = x[1 + order * ji + k - 1];
                l += c * q.get(j).powi(k as i32);
                r[ji] -= c * k as f64 * q.get(j).powi(k as i32 - 1);
            }
        }
        (l, r)
    };
    let (mut l_sq, mut l_max) = (0.0, 0.0f64);
    let mut r_sq = vec![0.0; joints.len()];
    let mut r_max = vec![0.0f64; joints.len()];
    for (q, (l, r)) in points.iter().zip(&exact) {
        let (pl, pr) = poly(q);
        l_sq += (pl - l).powi(2);
        l_max = l_max.max((pl - l).abs());
        for ji in 0..joints.len() {
            r_sq[ji] += (pr[ji] - r[ji]).powi(2);
            r_max[ji] = r_max[ji].max((pr[ji] - r[ji]).abs());
        }
    }
    let n = points.len() as f64;
    print!(
        "{} order {order} grid {}: L rms {:.4} max {:.4} mm;",
        args[1],
        points.len(),
        1e3 * (l_sq / n).sqrt(),
        1e3 * l_max
    );
    for (ji, j) in joints.iter().enumerate() {
        print!(
            " r_{} rms {:.3} max {:.3} mm;",
            j.name(),
            1e3 * (r_sq[ji] / n).sqrt(),
            1e3 * r_max[ji]
        );
    }
    println!();
    ExitCode::SUCCESS
}
