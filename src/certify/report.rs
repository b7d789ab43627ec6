//! The certification report of a world: what `natmo check --json` prints and what
//! `natmo/world/{world}` replies (`docs/interface.md`), as a typed value.

use serde::{Deserialize, Serialize};

use super::{DiffeoCheck, TuneStep, Tuned};
use crate::nav::{Form, NavigationFunction};
use crate::world::{Boundary, World};

/// One boundary of the world as fitted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoundaryReport {
    /// The name from the file (`workspace` for the workspace).
    pub name: String,
    /// The shape keyword (`ball`, `cuboid`, `polygon`, …).
    pub shape: String,
    /// The star centre.
    pub center: Vec<f64>,
    /// The model ball's radius: the largest ball about the centre inside the fitted
    /// envelope (obstacles), the smallest containing it (workspace).
    pub rho: f64,
    /// The largest radial error of the least-squares fit before inflation.
    pub fit_error: f64,
    /// The inflation that makes the envelope contain the true shape.
    pub margin: f64,
    /// Whether the envelope is the shape itself (balls, ellipses, ellipsoids).
    pub exact: bool,
    /// The shape's parameters as given in the file.
    pub params: serde_json::Value,
    /// For a part of a compound obstacle: the name of the part it is attached to (absent
    /// otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent: Option<String>,
    /// For such a part: its junction's purge centre (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub junction: Option<Vec<f64>>,
    /// For such a part: the collar width `ε` of its purge, in `β̃` (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub collar: Option<f64>,
}

impl BoundaryReport {
    fn part<const D: usize>(w: &World<D>, i: usize, nav: &crate::nav::Nav<D>) -> Self {
        let b = &w.obstacles[i];
        let mut r = Self::new(b);
        r.parent = b.parent.map(|p| w.obstacles[p].name.clone());
        r.junction = b.junction.map(|c| c.to_vec());
        if let crate::nav::Nav::Star(s) = nav {
            r.collar = s.map.leaves.iter().find(|l| l.id == i).map(|l| l.eps);
        }
        r
    }

    fn new<const D: usize>(b: &Boundary<D>) -> Self {
        BoundaryReport {
            name: b.name.clone(),
            shape: b.shape.clone(),
            center: b.implicit.center().to_vec(),
            rho: b.rho,
            fit_error: b.fit_error,
            margin: b.margin,
            exact: b.exact,
            params: b.spec.clone(),
            parent: None,
            junction: None,
            collar: None,
        }
    }
}

/// A critical point found by the census.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CriticalPointReport {
    /// Where it is.
    pub q: Vec<f64>,
    /// Morse index.
    pub index: usize,
    /// `φ(q)`.
    pub phi: f64,
    /// Hessian eigenvalues of the census function (of `φ` at the destination), ascending.
    pub eigenvalues: Vec<f64>,
    /// Whether the Hessian is numerically singular.
    pub degenerate: bool,
    /// Whether it is the destination.
    pub destination: bool,
}

/// The sizes of a census.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CensusSize {
    /// Starts tried.
    pub starts: usize,
    /// Of which seeds.
    pub seeds: usize,
    /// Starts that converged to an accepted critical point (the residual and Kantorovich
    /// tests passed).
    pub converged: usize,
    /// The same number under the name the census's rules use.
    #[serde(default)]
    pub accepted: usize,
    /// Starts that stopped at a point failing the residual test (not critical).
    #[serde(default)]
    pub rejected: usize,
    /// Starts that stopped with a small residual but failed the Kantorovich test.
    #[serde(default)]
    pub unresolved: usize,
    /// Clusters of those not near an accepted point: each blocks certification.
    #[serde(default)]
    pub unresolved_candidates: usize,
}

/// The model sphere world's census behind a star world's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelCensusReport {
    /// Starts tried.
    pub starts: usize,
    /// Starts that converged.
    pub converged: usize,
    /// Critical points by Morse index.
    pub counts_by_index: Vec<usize>,
    /// Whether it certified the model world.
    pub certified: bool,
}

/// A value per form; `None` (`null`) when there is none (a trial that never reached).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerForm {
    /// The paper's form.
    pub koditschek_rimon: Option<f64>,
    /// The conditioned form.
    pub conditioned: Option<f64>,
}

/// JSON writes non-finite numbers as `null`; read them back as NaN.
pub fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

impl PerForm {
    fn new(v: &[(Form, f64); 2]) -> Self {
        let get = |f: Form| {
            v.iter()
                .find(|(g, _)| *g == f)
                .map(|(_, x)| *x)
                .filter(|x| x.is_finite())
        };
        PerForm {
            koditschek_rimon: get(Form::KoditschekRimon),
            conditioned: get(Form::Conditioned),
        }
    }
}

fn sampled() -> super::prove::Certificate {
    super::prove::Certificate::Sampled
}

/// The report (see the module docs). Non-finite numbers (an unreached trial time) are
/// written as `null`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckReport {
    /// The world's name (as `world` in `natmo check`, and as `name` on the bus).
    pub world: String,
    /// The same name, under the key the bus contract uses.
    pub name: String,
    /// The file it was loaded from (`bus:<name>` for a world loaded over the bus).
    pub path: String,
    /// 2 or 3.
    pub dim: usize,
    /// Whether the census (and for star worlds the diffeomorphism check) passed, and no
    /// interval proof refuted it.
    pub certified: bool,
    /// How the certificate was obtained: `"sampled"` (the census), or `"proved"` when an
    /// interval proof (`natmo check --prove`) covers the whole function.
    #[serde(default = "sampled")]
    pub certificate: super::prove::Certificate,
    /// The interval proof's outcome and statistics (`null` without `--prove`).
    #[serde(default)]
    pub proof: Option<super::prove::Proof>,
    /// The function served.
    pub form: Form,
    /// The exponent.
    pub k: f64,
    /// The purging map's parameter (`null` for sphere worlds and compact switches).
    pub lambda: Option<f64>,
    /// The star-to-sphere map: `"compact"` or `"analytic"` (`null` for sphere worlds).
    #[serde(default)]
    pub transform: Option<crate::nav::Transform>,
    /// Compact switches: the collar widths `ε_j` in `β_j`, the workspace first (0 where no
    /// switch is needed), then the obstacles in file order (a compound obstacle's root for
    /// the compound; its other parts' collars are in `obstacles`).
    #[serde(default)]
    pub collars: Option<Vec<f64>>,
    /// Proportional gain.
    pub kp: f64,
    /// Damping gain.
    pub kd: f64,
    /// The destination.
    pub destination: Vec<f64>,
    /// `χ` of free space.
    pub euler_characteristic: i64,
    /// `Σ(−1)^index` over the critical points found.
    pub morse_sum: i64,
    /// The critical points, destination first.
    pub critical_points: Vec<CriticalPointReport>,
    /// What failed, one line each (empty when certified, except for census findings that a
    /// complete proof overruled, marked so).
    pub violations: Vec<String>,
    /// The census's size.
    pub census: CensusSize,
    /// Star worlds: the model sphere world's census.
    pub model_census: Option<ModelCensusReport>,
    /// Star worlds: the sampled diffeomorphism check of `h`.
    pub diffeomorphism: Option<DiffeoCheck>,
    /// Natural frequency of the gains at the destination, rad/s.
    pub omega: f64,
    /// Median `‖∇φ‖` at the trial starts, per form.
    pub median_gradient: PerForm,
    /// The slowest trial run's time to the goal at `ω = 1`, per form, s.
    pub trial_time_at_omega_1_s: PerForm,
    /// The workspace.
    pub workspace: BoundaryReport,
    /// The obstacles.
    pub obstacles: Vec<BoundaryReport>,
    /// The search log.
    pub tuning_steps: Vec<TuneStep>,
    /// Wall time of the tuning, s (0 when the result came from the cache).
    pub elapsed_s: f64,
}

impl CheckReport {
    /// The report of a tuned world.
    /// With the tuning's proof applied ([`CheckReport::with_proof`]): `certified` and
    /// `certificate` agree with [`Tuned::certified`] and [`Tuned::certificate`].
    pub fn new<const D: usize>(w: &World<D>, t: &Tuned<D>, elapsed_s: f64) -> Self {
        let cps = t
            .census
            .critical_points
            .iter()
            .map(|p| CriticalPointReport {
                q: p.q.to_vec(),
                index: p.index,
                phi: p.phi,
                eigenvalues: p.eigenvalues.to_vec(),
                degenerate: p.degenerate,
                destination: p.destination,
            })
            .collect();
        let r = CheckReport {
            world: w.name.clone(),
            name: w.name.clone(),
            path: w.path.display().to_string(),
            dim: D,
            certified: t.sampled_certified(),
            certificate: super::prove::Certificate::Sampled,
            proof: None,
            form: t.nav.form(),
            k: t.nav.k(),
            lambda: t.nav.lambda(),
            transform: t.nav.transform(),
            collars: match &t.nav {
                crate::nav::Nav::Star(s) => match &s.map.switches {
                    crate::nav::Switches::Compact { eps } => Some(eps.clone()),
                    crate::nav::Switches::Analytic { .. } => None,
                },
                crate::nav::Nav::Sphere(_) => None,
            },
            kp: t.kp,
            kd: t.kd,
            destination: w.destination.to_vec(),
            euler_characteristic: t.census.euler_characteristic,
            morse_sum: t.census.morse_sum,
            critical_points: cps,
            violations: t
                .diffeo
                .as_ref()
                .filter(|d| !d.passed())
                .map(|d| d.reason())
                .into_iter()
                .chain(t.census.violation_texts())
                .collect(),
            census: CensusSize {
                starts: t.census.starts,
                seeds: t.census.seeds,
                converged: t.census.converged,
                accepted: t.census.converged,
                rejected: t.census.rejected,
                unresolved: t.census.unresolved,
                unresolved_candidates: t.census.unresolved_points.len(),
            },
            model_census: t.model_census.as_ref().map(|m| ModelCensusReport {
                starts: m.starts,
                converged: m.converged,
                counts_by_index: m.counts(),
                certified: m.certified(),
            }),
            diffeomorphism: t.diffeo.clone(),
            omega: t.omega,
            median_gradient: PerForm::new(&t.median_gradient),
            trial_time_at_omega_1_s: PerForm::new(&t.trial_time_s),
            workspace: BoundaryReport::new(&w.workspace),
            obstacles: (0..w.obstacles.len())
                .map(|i| BoundaryReport::part(w, i, &t.nav))
                .collect(),
            tuning_steps: t.steps.clone(),
            elapsed_s,
        };
        match &t.proof {
            Some(p) => r.with_proof(p.clone()),
            None => r,
        }
    }

    /// The report with an interval proof's outcome: `certificate` becomes `"proved"` (and
    /// `certified` true, the census's lines marked as overruled) when the proof is complete;
    /// a proof that *refutes* the function
    /// (a proved spurious minimum or maximum) makes it uncertified, with its reasons first
    /// among the violations. An incomplete proof changes neither.
    pub fn with_proof(mut self, proof: super::prove::Proof) -> Self {
        if proof.refuted() {
            self.certified = false;
            let mut v: Vec<String> = proof
                .violations
                .iter()
                .map(|l| format!("proof: {l}"))
                .collect();
            v.append(&mut self.violations);
            self.violations = v;
        } else if proof.proved() {
            // The proof is a theorem; a census that disagreed missed something.
            self.certified = true;
            self.certificate = super::prove::Certificate::Proved;
            for v in &mut self.violations {
                *v = format!("census (overruled by the proof): {v}");
            }
        }
        self.proof = Some(proof);
        self
    }

    /// Critical points by Morse index `0..=dim`.
    pub fn counts(&self) -> Vec<usize> {
        let mut c = vec![0; self.dim + 1];
        for p in &self.critical_points {
            if p.index <= self.dim {
                c[p.index] += 1;
            }
        }
        c
    }
}
