//! The integrator of every Euclidean-state simulation (point masses, arms) and of every
//! planner's executor (attitude runs step RKMK4 on SO(3) instead: `crate::attitude::run`):
//! the Dormand–Prince 5(4) pair with error control, first-same-as-last (each stage is evaluated
//! once, and the last stage of an accepted step is the first of the next), and its
//! fourth-order continuous extension, so that a step can be inspected between its ends (the
//! clearance of a step is checked on the interpolant, not on an extrapolation).
//!
//! A [`System`] gives the derivative of its state and, with it, an auxiliary value of the
//! stage (the control and `φ`, say), or says that the stage left its domain: the step is then
//! rejected and quartered, so the integrator never steps through a boundary of the domain.
//! [`integrate`] hands every accepted [`Step`] to a callback that may stop the run.

/// Why a stage could not be evaluated.
#[derive(Clone, Debug, PartialEq)]
pub enum StageError {
    /// The state is outside the system's domain (outside free space): shorten the step.
    Outside,
    /// The system cannot answer (a remote controller failed): stop the run with this reason.
    Failed(String),
}

/// An ordinary differential equation `ẏ = f(t, y)` with a value computed alongside each
/// evaluation.
pub trait System {
    /// What one evaluation yields besides the derivative (the control at the state, `φ`, ...).
    type Aux: Clone;
    /// The length of the state vector.
    fn dim(&self) -> usize;
    /// Write `f(t, y)` into `dy` (of length [`System::dim`]) and return the stage's
    /// auxiliary value.
    fn eval(&self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<Self::Aux, StageError>;
}

/// Integrator settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OdeOptions {
    /// Relative error tolerance.
    pub rtol: f64,
    /// Absolute error tolerance.
    pub atol: f64,
    /// Largest step, s.
    pub max_step: f64,
    /// The first step tried, s.
    pub first_step: f64,
    /// Smallest step before the run gives up, s.
    pub min_step: f64,
    /// Most accepted steps.
    pub max_steps: usize,
    /// How the local error's components combine.
    pub norm: ErrorNorm,
}

/// How [`integrate`] measures a local error, each component over `atol + rtol·|y|`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ErrorNorm {
    /// The largest component (the point mass: every coordinate held to the tolerance).
    #[default]
    Max,
    /// The root mean square (the arm: many joints, Hairer's usual norm).
    Rms,
}

impl Default for OdeOptions {
    fn default() -> Self {
        OdeOptions {
            rtol: 1e-7,
            atol: 1e-9,
            max_step: f64::INFINITY,
            first_step: 1e-3,
            min_step: 1e-12,
            max_steps: 2_000_000,
            norm: ErrorNorm::Max,
        }
    }
}

/// One accepted step, with its dense output.
pub struct Step<'a, A> {
    /// Time at the start of the step.
    pub t0: f64,
    /// Step length.
    pub h: f64,
    /// State at the start.
    pub y0: &'a [f64],
    /// State at the end.
    pub y1: &'a [f64],
    /// Derivative at the end.
    pub dy1: &'a [f64],
    /// The auxiliary value at the end.
    pub aux: &'a A,
    /// Accepted steps so far, this one included.
    pub count: usize,
    k: &'a [Vec<f64>; 7],
}

impl<A> Step<'_, A> {
    /// Time at the end of the step.
    pub fn t1(&self) -> f64 {
        self.t0 + self.h
    }

    /// The continuous extension at `t0 + θh`, `θ ∈ [0, 1]`, into `out` (fourth order;
    /// Hairer, Nørsett and Wanner's dense output of the pair; exact at both ends).
    pub fn interpolate(&self, theta: f64, out: &mut [f64]) {
        let (h, k) = (self.h, self.k);
        let s1 = 1.0 - theta;
        for i in 0..out.len().min(self.y0.len()) {
            let r2 = self.y1[i] - self.y0[i];
            let r3 = h * k[0][i] - r2;
            let r4 = r2 - h * k[6][i] - r3;
            let r5 = h
                * (D[0] * k[0][i]
                    + D[2] * k[2][i]
                    + D[3] * k[3][i]
                    + D[4] * k[4][i]
                    + D[5] * k[5][i]
                    + D[6] * k[6][i]);
            out[i] = self.y0[i] + theta * (r2 + s1 * (r3 + theta * (r4 + s1 * r5)));
        }
    }
}

/// What the callback of [`integrate`] tells it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Go on.
    Continue,
    /// Stop after this step.
    Stop,
}

/// How an integration ended.
#[derive(Clone, Debug, PartialEq)]
pub enum End {
    /// The callback stopped it.
    Stopped,
    /// It reached the final time.
    FinalTime,
    /// The step fell below [`OdeOptions::min_step`] (a stage kept leaving the domain, or the
    /// error could not be controlled).
    StepTooSmall,
    /// [`OdeOptions::max_steps`] were taken.
    TooManySteps,
    /// The first state is outside the domain.
    OutsideAtStart,
    /// The system failed with this reason.
    Failed(String),
}

/// The result of [`integrate`].
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome<A> {
    /// Why it ended.
    pub end: End,
    /// Time at the end.
    pub t: f64,
    /// State at the end.
    pub y: Vec<f64>,
    /// The auxiliary value at the end (`None` when even the first state failed).
    pub aux: Option<A>,
    /// Accepted steps.
    pub steps: usize,
    /// Rejected step attempts (error too large, or a stage outside the domain).
    pub rejected: usize,
    /// Evaluations of the system.
    pub evals: usize,
}

/// Nodes of stages 2..7.
const C: [f64; 6] = [1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 6] = [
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
/// Fifth-order minus fourth-order weights (the error estimate).
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// Dense-output weights.
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// Integrate `sys` from `y0` at time 0 up to `t_max`, calling `on_step` after every accepted
/// step (it may stop the run). The local error is measured by [`OdeOptions::norm`].
pub fn integrate<S: System + ?Sized>(
    sys: &S,
    y0: &[f64],
    t_max: f64,
    o: &OdeOptions,
    on_step: &mut dyn FnMut(&Step<S::Aux>) -> Flow,
) -> Outcome<S::Aux> {
    integrate_from(sys, 0.0, y0, t_max, o, on_step)
}

/// [`integrate`] from `y0` at time `t0`. A fresh start: the first stage is evaluated at
/// `(t0, y0)` (nothing is carried over from an earlier run, so the first-same-as-last stage
/// of a state that jumped — a velocity kick — is never reused), and the first step is
/// [`OdeOptions::first_step`]. The last step is shortened to end at `t_max`.
pub fn integrate_from<S: System + ?Sized>(
    sys: &S,
    t0: f64,
    y0: &[f64],
    t_max: f64,
    o: &OdeOptions,
    on_step: &mut dyn FnMut(&Step<S::Aux>) -> Flow,
) -> Outcome<S::Aux> {
    let n = sys.dim();
    debug_assert_eq!(y0.len(), n);
    let mut y = y0.to_vec();
    let mut k: [Vec<f64>; 7] = std::array::from_fn(|_| vec![0.0; n]);
    let mut yi = vec![0.0; n];
    let mut y5 = vec![0.0; n];
    let mut evals = 1;
    let mut aux = match sys.eval(t0, &y, &mut k[0]) {
        Ok(a) => a,
        Err(e) => {
            return Outcome {
                end: match e {
                    StageError::Outside => End::OutsideAtStart,
                    StageError::Failed(s) => End::Failed(s),
                },
                t: t0,
                y,
                aux: None,
                steps: 0,
                rejected: 0,
                evals,
            };
        }
    };
    let (mut t, mut h) = (t0, o.first_step.min(o.max_step));
    let (mut steps, mut rejected) = (0usize, 0usize);
    let end = loop {
        if t >= t_max {
            break End::FinalTime;
        }
        if steps >= o.max_steps {
            break End::TooManySteps;
        }
        h = h.min(o.max_step).min(t_max - t);
        if h < o.min_step {
            break End::StepTooSmall;
        }
        // Stages 2..6, then the fifth-order solution and its derivative (stage 7).
        let mut stage_err = None;
        for s in 1..6 {
            for i in 0..n {
                let mut acc = y[i];
                for (j, kj) in k.iter().enumerate().take(s) {
                    acc += h * A[s - 1][j] * kj[i];
                }
                yi[i] = acc;
            }
            evals += 1;
            if let Err(e) = sys.eval(t + C[s - 1] * h, &yi, &mut k[s]) {
                stage_err = Some(e);
                break;
            }
        }
        let mut aux7 = None;
        if stage_err.is_none() {
            for i in 0..n {
                let mut acc = y[i];
                for (j, kj) in k.iter().enumerate().take(6) {
                    acc += h * A[5][j] * kj[i];
                }
                y5[i] = acc;
            }
            evals += 1;
            match sys.eval(t + h, &y5, &mut k[6]) {
                Ok(a) => aux7 = Some(a),
                Err(e) => stage_err = Some(e),
            }
        }
        match stage_err {
            Some(StageError::Failed(s)) => break End::Failed(s),
            Some(StageError::Outside) => {
                rejected += 1;
                h *= 0.25;
                continue;
            }
            None => {}
        }
        let (mut emax, mut esum): (f64, f64) = (0.0, 0.0);
        for i in 0..n {
            let mut e = 0.0;
            for (c, kj) in E.iter().zip(&k) {
                e += c * kj[i];
            }
            let sc = o.atol + o.rtol * crate::linalg::nan_max(y[i].abs(), y5[i].abs());
            let r = (h * e / sc).abs();
            emax = crate::linalg::nan_max(emax, r);
            esum += r * r;
        }
        let err = match o.norm {
            ErrorNorm::Max => emax,
            ErrorNorm::Rms => (esum / n.max(1) as f64).sqrt(),
        };
        if !err.is_finite() || err > 1.0 {
            rejected += 1;
            h *= if err.is_finite() {
                (0.9 * err.powf(-0.2)).clamp(0.1, 0.5)
            } else {
                0.25
            };
            continue;
        }
        // Accept.
        steps += 1;
        let a7 = aux7.expect("evaluated");
        let flow = on_step(&Step {
            t0: t,
            h,
            y0: &y,
            y1: &y5,
            dy1: &k[6],
            aux: &a7,
            count: steps,
            k: &k,
        });
        t += h;
        std::mem::swap(&mut y, &mut y5);
        k.swap(0, 6);
        aux = a7;
        if flow == Flow::Stop {
            break End::Stopped;
        }
        h *= if err == 0.0 {
            5.0
        } else {
            (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
        };
    };
    Outcome {
        end,
        t,
        y,
        aux: Some(aux),
        steps,
        rejected,
        evals,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The harmonic oscillator `ẍ = −x`, with the stage count as its auxiliary value.
    struct Osc;
    impl System for Osc {
        type Aux = ();
        fn dim(&self) -> usize {
            2
        }
        fn eval(&self, _: f64, y: &[f64], dy: &mut [f64]) -> Result<(), StageError> {
            dy[0] = y[1];
            dy[1] = -y[0];
            Ok(())
        }
    }

    #[test]
    fn oscillator_and_its_interpolant_match_the_exact_solution() {
        let o = OdeOptions {
            rtol: 1e-10,
            atol: 1e-12,
            max_step: 0.3,
            ..Default::default()
        };
        let mut worst: f64 = 0.0;
        let mut buf = [0.0; 2];
        let out = integrate(&Osc, &[1.0, 0.0], 10.0, &o, &mut |s| {
            // Ends exact, interior to the dense output's order.
            s.interpolate(0.0, &mut buf);
            assert_eq!(buf[0], s.y0[0]);
            s.interpolate(1.0, &mut buf);
            assert!((buf[0] - s.y1[0]).abs() < 1e-14);
            for th in [0.25, 0.5, 0.75] {
                s.interpolate(th, &mut buf);
                let t = s.t0 + th * s.h;
                worst = crate::linalg::nan_max(
                    crate::linalg::nan_max(worst, (buf[0] - t.cos()).abs()),
                    (buf[1] + t.sin()).abs(),
                );
            }
            Flow::Continue
        });
        assert_eq!(out.end, End::FinalTime);
        assert!((out.t - 10.0).abs() < 1e-12);
        assert!((out.y[0] - 10f64.cos()).abs() < 1e-8, "{:?}", out.y);
        assert!(worst < 1e-7, "interpolant error {worst}");
        // First same as last: 6 evaluations per attempted step, plus the first.
        assert_eq!(out.evals, 1 + 6 * (out.steps + out.rejected));
    }

    /// `ẋ = 1` on the domain `x < 1`: steps that would leave it are shortened, never taken.
    struct Wall;
    impl System for Wall {
        type Aux = f64;
        fn dim(&self) -> usize {
            1
        }
        fn eval(&self, _: f64, y: &[f64], dy: &mut [f64]) -> Result<f64, StageError> {
            if y[0] >= 1.0 {
                return Err(StageError::Outside);
            }
            dy[0] = 1.0;
            Ok(y[0])
        }
    }

    #[test]
    fn stages_outside_the_domain_shorten_the_step() {
        let mut last = 0.0;
        let out = integrate(&Wall, &[0.0], 5.0, &OdeOptions::default(), &mut |s| {
            assert!(s.y1[0] < 1.0);
            last = *s.aux;
            Flow::Continue
        });
        assert_eq!(out.end, End::StepTooSmall);
        assert!(out.y[0] < 1.0 && out.y[0] > 1.0 - 1e-9, "{:?}", out.y);
        assert_eq!(last, out.y[0]);
        let bad = integrate(&Wall, &[2.0], 1.0, &OdeOptions::default(), &mut |_| {
            Flow::Continue
        });
        assert_eq!(bad.end, End::OutsideAtStart);
    }
}
