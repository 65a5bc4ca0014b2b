//! Dormand–Prince 5(4) explicit Runge–Kutta integrator with adaptive step-size control
//! (Dormand & Prince 1980; Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.4–II.6: error norm
//! eq. 4.11; the PI step-size controller of §IV.2 ("stabilized step size control",
//! Gustafsson) with β = 0.04, α = 1/5 − 0.75 β, safety factor 0.9, factor limits 0.2–5, no
//! increase right after a rejection, and the elementary controller `0.9 err^(−1/5)` to shorten
//! a rejected step; FSAL, also across calls that continue from where the last
//! one stopped; Shampine's 4th-order dense output, §II.6, eq. 6.12 and the coefficients of
//! Hairer's DOPRI5 code). The local error is controlled to `atol + rtol·|y|` per component in
//! the RMS norm; the global error of a whole simulation is estimated by the caller by
//! repeating it with a tenfold tighter tolerance (see `simulate::forward`).
//!
//! The PI controller matters here: the forward model's fibre-length states are stiff at low
//! activation, so the step size sits at the explicit method's stability limit, where the
//! elementary controller (β = 0) alternates between too long and too short steps (on the
//! standard model one trial step in five was rejected).

/// Settings of the integrator.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IntegratorSettings {
    pub rtol: f64,
    pub atol: f64,
    /// Largest step [s].
    pub max_step: f64,
    /// Smallest step [s]; a step below it is a failure.
    pub min_step: f64,
    /// Step budget per `integrate` call.
    pub max_steps: usize,
}

impl Default for IntegratorSettings {
    fn default() -> Self {
        IntegratorSettings {
            rtol: 1e-6,
            atol: 1e-8,
            max_step: 5e-3,
            min_step: 1e-9,
            max_steps: 2_000_000,
        }
    }
}

/// Counters of an integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IntegratorStats {
    pub accepted_steps: usize,
    pub rejected_steps: usize,
    pub rhs_evaluations: usize,
    pub smallest_step: f64,
    pub largest_step: f64,
}

impl IntegratorStats {
    pub fn merge(&mut self, o: &IntegratorStats) {
        self.accepted_steps += o.accepted_steps;
        self.rejected_steps += o.rejected_steps;
        self.rhs_evaluations += o.rhs_evaluations;
        if self.smallest_step == 0.0
            || (o.smallest_step > 0.0 && o.smallest_step < self.smallest_step)
        {
            self.smallest_step = o.smallest_step;
        }
        self.largest_step = self.largest_step.max(o.largest_step);
    }
}

/// Why an integration stopped early. `E` is the error of the right-hand side (for the forward
/// model, [`crate::simulate::forward::ForwardError`]).
#[derive(Debug, Clone, PartialEq)]
pub enum IntegrationError<E> {
    /// The right-hand side could not be evaluated (e.g. the leg could not reach the pedal).
    Rhs {
        t: f64,
        error: E,
    },
    StepTooSmall {
        t: f64,
        step: f64,
    },
    TooManySteps {
        t: f64,
    },
}

impl<E: std::fmt::Display> std::fmt::Display for IntegrationError<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            IntegrationError::Rhs { t, error } => {
                write!(f, "right-hand side failed at t = {t:.6} s: {error}")
            }
            IntegrationError::StepTooSmall { t, step } => write!(
                f,
                "step size {step:.3e} s below the minimum at t = {t:.6} s"
            ),
            IntegrationError::TooManySteps { t } => {
                write!(f, "step budget exhausted at t = {t:.6} s")
            }
        }
    }
}

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// 5th-order weights: the last row of A (first same as last, FSAL).
const B5: [f64; 7] = {
    let r = A[6];
    [r[0], r[1], r[2], r[3], r[4], r[5], 0.0]
};
/// 4th-order weights.
const B4: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

/// PI controller exponent on the previous accepted error (Hairer et al. I, §IV.2).
const BETA: f64 = 0.04;
/// Exponent on the current error: 1/5 − 0.75 β.
const ALPHA: f64 = 0.2 - 0.75 * BETA;

/// Dense-output coefficients of Shampine's continuous extension (Hairer's DOPRI5, `d1`–`d7`;
/// `d2` = 0).
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// An adaptive integrator that keeps its proposed step, its controller memory and its last
/// derivative between calls.
pub struct Dopri5 {
    pub settings: IntegratorSettings,
    h: f64,
    k: Vec<Vec<f64>>,
    ytmp: Vec<f64>,
    ynew: Vec<f64>,
    /// Error norm of the last accepted step (the PI controller's memory).
    err_old: f64,
    /// The time at which `k[0]` holds f(t, `fsal_y`), if any (FSAL across calls).
    fsal_t: Option<f64>,
    fsal_y: Vec<f64>,
}

impl Dopri5 {
    pub fn new(settings: IntegratorSettings, n: usize) -> Self {
        Dopri5 {
            settings,
            h: 0.0,
            k: vec![vec![0.0; n]; 7],
            ytmp: vec![0.0; n],
            ynew: vec![0.0; n],
            err_old: 1e-4,
            fsal_t: None,
            fsal_y: vec![0.0; n],
        }
    }

    /// Forget the last derivative, so that the next call evaluates f(t0, y) afresh even when
    /// it continues the last one (the right-hand side changed, e.g. an excitation jumped).
    pub fn forget_last_derivative(&mut self) {
        self.fsal_t = None;
    }

    /// Advance `y` from `t0` to exactly `t1` (> t0). `rhs(t, y, dy)` returns `Err(error)`
    /// when it cannot be evaluated. Returns the step counters of this call.
    pub fn integrate<F, E>(
        &mut self,
        rhs: &mut F,
        t0: f64,
        t1: f64,
        y: &mut [f64],
    ) -> Result<IntegratorStats, IntegrationError<E>>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), E>,
    {
        self.integrate_dense(rhs, t0, t1, y, &[], &mut Vec::new())
    }

    /// [`Dopri5::integrate`] that also returns the solution at the times `outputs` (sorted,
    /// in (t0, t1]) by the method's dense output, one state per time pushed onto `states`,
    /// without shortening a step to land on them. An output at the end of a step is that
    /// step's solution itself.
    pub fn integrate_dense<F, E>(
        &mut self,
        rhs: &mut F,
        t0: f64,
        t1: f64,
        y: &mut [f64],
        outputs: &[f64],
        states: &mut Vec<Vec<f64>>,
    ) -> Result<IntegratorStats, IntegrationError<E>>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), E>,
    {
        let n = y.len();
        let s = self.settings;
        let mut stats = IntegratorStats::default();
        let mut t = t0;
        let mut next_output = 0;
        // f(t0, y) is k[0] already when this call continues the last one's final state.
        let continues = self.fsal_t == Some(t0) && self.fsal_y.as_slice() == &*y;
        if !continues {
            rhs(t, y, &mut self.k[0]).map_err(|error| IntegrationError::Rhs { t, error })?;
            stats.rhs_evaluations += 1;
        }
        self.fsal_t = None;
        let mut rejected_last = false;
        if self.h <= 0.0 {
            // Initial step from the derivative scale (Hairer et al. II.4, simplified).
            let mut d0: f64 = 0.0;
            let mut d1: f64 = 0.0;
            for i in 0..n {
                let sc = s.atol + s.rtol * y[i].abs();
                d0 += (y[i] / sc).powi(2);
                d1 += (self.k[0][i] / sc).powi(2);
            }
            let (d0, d1) = ((d0 / n as f64).sqrt(), (d1 / n as f64).sqrt());
            self.h = if d0 < 1e-5 || d1 < 1e-5 {
                1e-6
            } else {
                0.01 * d0 / d1
            };
            self.h = self.h.min(s.max_step);
        }
        while t < t1 {
            if stats.accepted_steps + stats.rejected_steps >= s.max_steps {
                return Err(IntegrationError::TooManySteps { t });
            }
            let mut h = self.h.min(s.max_step);
            let last = t + h >= t1 - 1e-14 * t1.abs().max(1.0);
            if last {
                h = t1 - t;
            }
            // A failed evaluation at a trial stage rejects the step (the trial state may be
            // unphysical when the step is too long); only a failure at an accepted state, or one
            // that persists down to the minimum step, ends the integration.
            let mut stage_failure: Option<(f64, E)> = None;
            for st in 1..7 {
                for i in 0..n {
                    let mut acc = y[i];
                    for j in 0..st {
                        acc += h * A[st][j] * self.k[j][i];
                    }
                    self.ytmp[i] = acc;
                }
                let (_, krest) = self.k.split_at_mut(st);
                stats.rhs_evaluations += 1;
                if let Err(m) = rhs(t + C[st] * h, &self.ytmp, &mut krest[0]) {
                    stage_failure = Some((t + C[st] * h, m));
                    break;
                }
                if st == 6 {
                    self.ynew.copy_from_slice(&self.ytmp);
                }
            }
            if let Some((ts, error)) = stage_failure {
                stats.rejected_steps += 1;
                rejected_last = true;
                self.h = h * 0.25;
                if self.h < s.min_step {
                    return Err(IntegrationError::Rhs { t: ts, error });
                }
                continue;
            }
            // Error estimate y5 − y4.
            let mut err: f64 = 0.0;
            for i in 0..n {
                let mut e = 0.0;
                for j in 0..7 {
                    e += (B5[j] - B4[j]) * self.k[j][i];
                }
                let sc = s.atol + s.rtol * y[i].abs().max(self.ynew[i].abs());
                err += (h * e / sc).powi(2);
            }
            let err = (err / n as f64).sqrt();
            if !err.is_finite() {
                stats.rejected_steps += 1;
                rejected_last = true;
                self.h = h * 0.2;
                if self.h < s.min_step {
                    return Err(IntegrationError::StepTooSmall { t, step: self.h });
                }
                continue;
            }
            if err <= 1.0 {
                // PI control (no increase right after a rejection).
                let mut factor = if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-ALPHA) * self.err_old.powf(BETA)).clamp(0.2, 5.0)
                };
                if rejected_last {
                    factor = factor.min(1.0);
                }
                rejected_last = false;
                self.err_old = err.max(1e-4);
                let t_new = if last { t1 } else { t + h };
                while next_output < outputs.len() && (last || outputs[next_output] <= t_new) {
                    let to = outputs[next_output];
                    states.push(if to >= t_new {
                        self.ynew.clone()
                    } else {
                        self.dense_output(y, h, (to - t) / h)
                    });
                    next_output += 1;
                }
                t = t_new;
                y.copy_from_slice(&self.ynew);
                let (first, rest) = self.k.split_at_mut(1);
                first[0].copy_from_slice(&rest[5]); // FSAL
                stats.accepted_steps += 1;
                stats.smallest_step = if stats.smallest_step == 0.0 {
                    h
                } else {
                    stats.smallest_step.min(h)
                };
                stats.largest_step = stats.largest_step.max(h);
                if !last || h >= self.h {
                    self.h = h * factor;
                }
            } else {
                stats.rejected_steps += 1;
                rejected_last = true;
                self.h = h * (0.9 * err.powf(-0.2)).clamp(0.2, 1.0);
                if self.h < s.min_step {
                    return Err(IntegrationError::StepTooSmall { t, step: self.h });
                }
            }
        }
        self.fsal_t = Some(t);
        self.fsal_y.copy_from_slice(y);
        Ok(stats)
    }

    /// The continuous extension at `t + θh` of the step just taken from `y` (`k` holds its
    /// stages, `ynew` its solution): Hairer et al. I, eq. II.6.12 with
    /// `y(θ) = y + θ(Δ + (1−θ)(b + θ(Δ − h k7 − b + (1−θ) h Σ d_j k_j)))`, `Δ = ynew − y`,
    /// `b = h k1 − Δ`.
    fn dense_output(&self, y: &[f64], h: f64, theta: f64) -> Vec<f64> {
        let th1 = 1.0 - theta;
        (0..y.len())
            .map(|i| {
                let ydiff = self.ynew[i] - y[i];
                let bspl = h * self.k[0][i] - ydiff;
                let r4 = ydiff - h * self.k[6][i] - bspl;
                let mut r5 = 0.0;
                for (j, d) in D.iter().enumerate() {
                    r5 += d * self.k[j][i];
                }
                y[i] + theta * (ydiff + th1 * (bspl + theta * (r4 + th1 * h * r5)))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_oscillator_accuracy() {
        let mut rhs = |_t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -y[0];
            Ok::<(), String>(())
        };
        for &tol in &[1e-6, 1e-9] {
            let mut integ = Dopri5::new(
                IntegratorSettings {
                    rtol: tol,
                    atol: tol,
                    max_step: 1.0,
                    ..Default::default()
                },
                2,
            );
            let mut y = [1.0, 0.0];
            let mut t = 0.0;
            for k in 1..=10 {
                let t1 = k as f64;
                integ.integrate(&mut rhs, t, t1, &mut y).unwrap();
                t = t1;
            }
            let err = ((y[0] - 10f64.cos()).powi(2) + (y[1] + 10f64.sin()).powi(2)).sqrt();
            assert!(err < 50.0 * tol, "tol {tol}: error {err}");
        }
    }

    /// Dense output: on one step of length h from the exact state, the interpolant's error is
    /// O(h⁵) (4th-order continuous extension), checked by halving h; and an output at the end
    /// of the step is the step's solution itself.
    #[test]
    fn dense_output_is_fourth_order() {
        let mut rhs = |_t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -y[0];
            Ok::<(), String>(())
        };
        let mut error = |h: f64| {
            let mut integ = Dopri5::new(
                IntegratorSettings {
                    rtol: 1.0,
                    atol: 1e30, // accept any step: one step of exactly h
                    max_step: h,
                    ..Default::default()
                },
                2,
            );
            integ.h = h;
            let mut y = [1.0, 0.0];
            let outputs = [0.3 * h, 0.5 * h, 0.8 * h, h];
            let mut states = Vec::new();
            let stats = integ
                .integrate_dense(&mut rhs, 0.0, h, &mut y, &outputs, &mut states)
                .unwrap();
            assert_eq!(stats.accepted_steps, 1);
            assert_eq!(states.len(), outputs.len());
            assert_eq!(states[3], y.to_vec());
            outputs[..3]
                .iter()
                .zip(&states)
                .map(|(t, s)| (s[0] - t.cos()).abs().max((s[1] + t.sin()).abs()))
                .fold(0.0, f64::max)
        };
        let (e1, e2) = (error(0.4), error(0.2));
        let order = (e1 / e2).log2();
        assert!(
            (4.5..5.6).contains(&order),
            "errors {e1:.3e}, {e2:.3e}: observed order {order:.2}"
        );
    }

    /// Samples by dense output agree with stopping the integrator at each sample time (to the
    /// tolerance), and a call that continues the last one reuses its final derivative.
    #[test]
    fn dense_output_matches_stopping_and_reuses_the_last_derivative() {
        let mut rhs = |t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[1];
            dy[1] = -y[0] + (3.0 * t).sin();
            Ok::<(), String>(())
        };
        let settings = IntegratorSettings {
            rtol: 1e-9,
            atol: 1e-11,
            max_step: 1.0,
            ..Default::default()
        };
        let times: Vec<f64> = (1..=40).map(|k| 0.05 * k as f64).collect();
        let mut dense = Dopri5::new(settings, 2);
        let mut y = [1.0, 0.0];
        let mut states = Vec::new();
        dense
            .integrate_dense(&mut rhs, 0.0, 2.0, &mut y, &times, &mut states)
            .unwrap();
        let mut stopping = Dopri5::new(settings, 2);
        let mut z = [1.0, 0.0];
        let mut t = 0.0;
        let mut evaluations = 0;
        for (k, &to) in times.iter().enumerate() {
            let s = stopping.integrate(&mut rhs, t, to, &mut z).unwrap();
            // Only the first call evaluates f at its start.
            let first = usize::from(k == 0);
            assert_eq!(
                s.rhs_evaluations,
                first + 6 * (s.accepted_steps + s.rejected_steps)
            );
            evaluations += s.rhs_evaluations;
            t = to;
            let d = (states[k][0] - z[0]).abs().max((states[k][1] - z[1]).abs());
            assert!(d < 1e-7, "t = {to}: dense {:?} vs stopped {z:?}", states[k]);
        }
        assert!(evaluations > 0);
        assert_eq!(states[39], y.to_vec());
    }

    #[test]
    fn rhs_failure_is_reported() {
        let mut rhs = |t: f64, _y: &[f64], dy: &mut [f64]| {
            dy[0] = 1.0;
            if t > 0.5 {
                Err("out of reach".to_string())
            } else {
                Ok(())
            }
        };
        let mut integ = Dopri5::new(IntegratorSettings::default(), 1);
        let mut y = [0.0];
        let e = integ.integrate(&mut rhs, 0.0, 1.0, &mut y).unwrap_err();
        assert!(matches!(e, IntegrationError::Rhs { .. }));
    }
}
