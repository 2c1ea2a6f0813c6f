//! Explicit Runge-Kutta steps: classical RK4 (the paper's fixed 10 ms) and Dormand-Prince 5(4)
//! with its embedded error estimate and 4th-order continuous extension (dense output).
//! Both write into preallocated stage vectors; nothing allocates.

use nalgebra::DVector;

/// Which integrator drives a run.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "method", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Integrator {
    /// Classical fourth-order Runge-Kutta with a fixed step (s).
    Rk4 {
        /// The step (s).
        step: f64,
    },
    /// Adaptive Dormand-Prince 5(4): relative and absolute tolerances, largest step (s).
    DormandPrince {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
        #[serde(default = "default_max_step")]
        /// Largest step (s).
        max_step: f64,
        /// Budget of attempted steps (accepted and rejected) for the whole run: a stiff or
        /// singular stretch stops with a named reason instead of crawling without end.
        #[serde(default = "default_max_steps", skip_serializing_if = "is_default_max_steps")]
        max_steps: u64,
    },
}

fn default_max_step() -> f64 {
    0.01
}

/// Default budget of attempted adaptive steps in one run. A smooth 10 s paper run takes a few
/// thousand; 10^6 is about 7 * 10^6 evaluations, seconds of work on the robots brace ships.
pub const DEFAULT_MAX_STEPS: u64 = 1_000_000;

/// Most fixed steps one RK4 run may take (`duration / integrator.step`).
pub const MAX_RK4_STEPS: f64 = 1e8;

fn default_max_steps() -> u64 {
    DEFAULT_MAX_STEPS
}

fn is_default_max_steps(n: &u64) -> bool {
    *n == DEFAULT_MAX_STEPS
}

/// Integrator settings that cannot run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IntegratorError {
    /// An RK4 step (s) that is not positive and finite.
    #[error("integrator.step = {0} must be positive")]
    Step(f64),
    #[error("integrator.rtol = {rtol}, atol = {atol} must be positive")]
    /// Relative or absolute tolerances that are not positive and finite.
    Tolerances {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
    },
    /// A largest adaptive step (s) that is not positive.
    #[error("integrator.max_step = {0} must be positive")]
    MaxStep(f64),
    /// A step budget of zero.
    #[error("integrator.max_steps = 0 must be at least 1")]
    NoSteps,
}

impl IntegratorError {
    /// Always [`crate::ErrorKind::Input`].
    pub fn kind(&self) -> crate::ErrorKind {
        crate::ErrorKind::Input
    }
}

impl Integrator {
    /// Check the step or the tolerances: positive, finite, within bounds; the message names the field.
    pub fn validate(&self) -> Result<(), IntegratorError> {
        match *self {
            Integrator::Rk4 { step } if !(step.is_finite() && step > 0.0) => {
                Err(IntegratorError::Step(step))
            }
            Integrator::DormandPrince { rtol, atol, max_step, max_steps } => {
                if !(rtol > 0.0 && atol > 0.0 && rtol.is_finite() && atol.is_finite()) {
                    Err(IntegratorError::Tolerances { rtol, atol })
                } else if !(max_step.is_finite() && max_step > 0.0) {
                    Err(IntegratorError::MaxStep(max_step))
                } else if max_steps == 0 {
                    Err(IntegratorError::NoSteps)
                } else {
                    Ok(())
                }
            }
            _ => Ok(()),
        }
    }
}

// Dormand-Prince 5(4) tableau.
const C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
/// Fifth-order weights minus the embedded fourth-order ones.
const E: [f64; 7] =
    [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];
/// Dense-output weights of the continuous extension.
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// A right-hand side `y' = f(t, y)` that may fail.
pub trait Rhs {
    /// Why an evaluation failed.
    type Error;
    /// Write `f(t, y)` into `dy`.
    fn eval(&mut self, t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) -> Result<(), Self::Error>;
}

/// Stage storage shared by both methods.
#[derive(Clone, Debug)]
pub struct Stages {
    /// Stage derivatives `k_1..k_7` (Dormand-Prince; RK4 uses four).
    pub k: [DVector<f64>; 7],
    /// Scratch state of a stage.
    pub tmp: DVector<f64>,
    /// Error estimate of the last Dormand-Prince step.
    pub err: DVector<f64>,
    /// Dense-output coefficients of the last step (RK4: cubic Hermite).
    pub cont: [DVector<f64>; 5],
    /// Length of the last step (s).
    pub last_h: f64,
    /// Whether the last step was Dormand-Prince (else RK4).
    pub dopri: bool,
}

impl Stages {
    /// Stages of a state of `dim` entries.
    pub fn new(dim: usize) -> Self {
        let z = || DVector::zeros(dim);
        Stages {
            k: [z(), z(), z(), z(), z(), z(), z()],
            tmp: z(),
            err: z(),
            cont: [z(), z(), z(), z(), z()],
            last_h: 0.0,
            dopri: false,
        }
    }

    /// One RK4 step from `(t, y)` whose derivative is already in `k[0]`; writes `y_new`.
    /// Leaves `f(t + h, y_new)` unevaluated.
    pub fn rk4<F: Rhs>(&mut self, f: &mut F, t: f64, y: &DVector<f64>, h: f64, y_new: &mut DVector<f64>) -> Result<(), F::Error> {
        let [k1, k2, k3, k4, ..] = &mut self.k;
        // tmp = y + a k, entry by entry (the rounding of `a * k + y`, as an axpy gives it).
        fn stage(tmp: &mut DVector<f64>, y: &DVector<f64>, a: f64, k: &DVector<f64>) {
            for ((t, y), k) in tmp.as_mut_slice().iter_mut().zip(y.as_slice()).zip(k.as_slice()) {
                *t = a * k + y;
            }
        }
        stage(&mut self.tmp, y, 0.5 * h, k1);
        f.eval(t + 0.5 * h, &self.tmp, k2)?;
        stage(&mut self.tmp, y, 0.5 * h, k2);
        f.eval(t + 0.5 * h, &self.tmp, k3)?;
        stage(&mut self.tmp, y, h, k3);
        f.eval(t + h, &self.tmp, k4)?;
        // y + h/6 k1 + h/3 k2 + h/3 k3 + h/6 k4, summed left to right.
        let (a1, a2) = (h / 6.0, h / 3.0);
        let ks = (k1.as_slice(), k2.as_slice(), k3.as_slice(), k4.as_slice());
        for (j, (out, y)) in y_new.as_mut_slice().iter_mut().zip(y.as_slice()).enumerate() {
            let mut v = a1 * ks.0[j] + y;
            v = a2 * ks.1[j] + v;
            v = a2 * ks.2[j] + v;
            *out = a1 * ks.3[j] + v;
        }
        self.last_h = h;
        self.dopri = false;
        Ok(())
    }

    /// One Dormand-Prince step from `(t, y)` with `k[0] = f(t, y)`; writes `y_new`, the error
    /// estimate in `err`, and `k[6] = f(t + h, y_new)` (first same as last).
    pub fn dopri<F: Rhs>(&mut self, f: &mut F, t: f64, y: &DVector<f64>, h: f64, y_new: &mut DVector<f64>) -> Result<(), F::Error> {
        for s in 1..7 {
            self.tmp.copy_from(y);
            for (j, &a) in A[s].iter().enumerate().take(s) {
                if a != 0.0 {
                    self.tmp.axpy(h * a, &self.k[j], 1.0);
                }
            }
            if s == 6 {
                y_new.copy_from(&self.tmp);
            }
            let (head, tail) = self.k.split_at_mut(s);
            let _ = head;
            f.eval(t + C[s] * h, &self.tmp, &mut tail[0])?;
        }
        self.err.fill(0.0);
        for (j, &e) in E.iter().enumerate() {
            if e != 0.0 {
                self.err.axpy(h * e, &self.k[j], 1.0);
            }
        }
        self.last_h = h;
        self.dopri = true;
        Ok(())
    }

    /// Prepare dense output over the last step `y -> y_new` (`k[0]` at its start; for RK4,
    /// `f_new` the derivative at its end).
    pub fn prepare_dense(&mut self, y: &DVector<f64>, y_new: &DVector<f64>, f_new: &DVector<f64>) {
        let h = self.last_h;
        let [c0, c1, c2, c3, c4] = &mut self.cont;
        c0.copy_from(y);
        c1.copy_from(y_new);
        *c1 -= &*c0; // ydiff
        c2.copy_from(&self.k[0]);
        *c2 *= h;
        *c2 -= &*c1; // h f0 - ydiff
        c3.copy_from(&*c1);
        c3.axpy(-h, f_new, 1.0);
        *c3 -= &*c2; // ydiff - h f1 - (h f0 - ydiff)
        c4.fill(0.0);
        if self.dopri {
            for (j, &d) in D.iter().enumerate() {
                if d != 0.0 {
                    c4.axpy(h * d, &self.k[j], 1.0);
                }
            }
        }
    }

    /// `y(t0 + theta h)` on the last step, `theta` in [0, 1]. With the DOPRI coefficients this is
    /// the 4th-order continuous extension; for RK4 (`cont[4] = 0`) the cubic Hermite interpolant.
    pub fn dense(&self, theta: f64, out: &mut DVector<f64>) {
        let [c0, c1, c2, c3, c4] = &self.cont;
        let s = 1.0 - theta;
        for i in 0..out.len() {
            out[i] = c0[i] + theta * (c1[i] + s * (c2[i] + theta * (c3[i] + s * c4[i])));
        }
    }
}

/// Weighted RMS norm of the error estimate.
pub fn error_norm(err: &DVector<f64>, y: &DVector<f64>, y_new: &DVector<f64>, rtol: f64, atol: f64) -> f64 {
    let mut s = 0.0;
    for i in 0..err.len() {
        let sc = atol + rtol * y[i].abs().max(y_new[i].abs());
        s += (err[i] / sc).powi(2);
    }
    (s / err.len() as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator y'' = -y.
    struct Osc;
    impl Rhs for Osc {
        type Error = ();
        fn eval(&mut self, _t: f64, y: &DVector<f64>, dy: &mut DVector<f64>) -> Result<(), ()> {
            dy[0] = y[1];
            dy[1] = -y[0];
            Ok(())
        }
    }

    #[test]
    fn rk4_is_fourth_order() {
        let err = |h: f64| {
            let mut st = Stages::new(2);
            let mut y = DVector::from_vec(vec![1.0, 0.0]);
            let mut yn = y.clone();
            let steps = (1.0 / h).round() as usize;
            for k in 0..steps {
                Osc.eval(k as f64 * h, &y, &mut st.k[0]).unwrap();
                st.rk4(&mut Osc, k as f64 * h, &y, h, &mut yn).unwrap();
                y.copy_from(&yn);
            }
            (y[0] - 1f64.cos()).abs()
        };
        let ratio = err(0.02) / err(0.01);
        assert!((ratio - 16.0).abs() < 1.0, "ratio {ratio}");
    }

    #[test]
    fn dopri_step_and_dense_output_are_accurate() {
        let mut st = Stages::new(2);
        let y = DVector::from_vec(vec![1.0, 0.0]);
        let mut yn = y.clone();
        let h = 0.1;
        Osc.eval(0.0, &y, &mut st.k[0]).unwrap();
        st.dopri(&mut Osc, 0.0, &y, h, &mut yn).unwrap();
        assert!((yn[0] - h.cos()).abs() < 1e-8 && (yn[1] + h.sin()).abs() < 1e-8);
        // The embedded estimate is of the size of the 4th-order error.
        assert!(st.err.amax() < 1e-6 && st.err.amax() > 1e-12);
        let f1 = st.k[6].clone();
        st.prepare_dense(&y, &yn, &f1);
        let mut out = y.clone();
        for theta in [0.0, 0.3, 0.5, 0.77, 1.0] {
            st.dense(theta, &mut out);
            let t = theta * h;
            assert!((out[0] - t.cos()).abs() < 1e-8, "theta {theta}: {}", out[0] - t.cos());
        }
        // Dense output is 4th order: halving h shrinks the midpoint error ~32x.
        let mid_err = |h: f64| {
            let mut st = Stages::new(2);
            let mut yn = y.clone();
            Osc.eval(0.0, &y, &mut st.k[0]).unwrap();
            st.dopri(&mut Osc, 0.0, &y, h, &mut yn).unwrap();
            let f1 = st.k[6].clone();
            st.prepare_dense(&y, &yn, &f1);
            let mut out = y.clone();
            st.dense(0.5, &mut out);
            (out[0] - (0.5 * h).cos()).abs()
        };
        let r = mid_err(0.4) / mid_err(0.2);
        assert!(r > 20.0, "dense-output order ratio {r}");
    }
}
