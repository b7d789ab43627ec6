//! Khatib's artificial potential field (1986) in its standard form:
//!
//! `U(q) = ½ ζ ‖q − goal‖² + Σ_i ½ η (1/d_i(q) − 1/d₀)²` over the boundaries `i` with
//! `d_i(q) < d₀`, where `d_i` is the distance to boundary `i`'s true shape (parry) and `d₀` the
//! influence distance. The path follows `−∇U` in steps of fixed length (the gradient of each
//! `d_i` by central differences of parry's distance), each step a checked segment. It
//! stalls where `‖∇U‖` vanishes away from the goal — the local minima potential fields are
//! known for — or when the goal distance stops falling; the plan is then `approximate`, its
//! path ending at the point closest to the goal.

use super::{Checker, Clock, Param, Plan, Planner, Problem, Status, Termination, dist};

/// The field's parameters.
#[derive(Clone, Copy, Debug)]
pub struct Apf {
    /// Attraction gain ζ.
    pub zeta: f64,
    /// Repulsion gain η.
    pub eta: f64,
    /// Influence distance d₀, as a fraction of the box's diagonal.
    pub influence: f64,
    /// Step length, as a fraction of the box's diagonal.
    pub step: f64,
    /// Steps without a new closest approach to the goal before the descent counts as stalled.
    pub patience: usize,
}

impl Default for Apf {
    fn default() -> Self {
        Apf {
            zeta: 1.0,
            eta: 1.0,
            influence: 0.05,
            step: 0.002,
            patience: 2000,
        }
    }
}

impl Apf {
    /// `∇U(q)`.
    fn gradient<const D: usize>(&self, p: &Problem<D>, q: &[f64; D], d0: f64, h: f64) -> [f64; D] {
        let w = p.world;
        let mut g: [f64; D] = std::array::from_fn(|i| self.zeta * (q[i] - p.goal[i]));
        let mut add = |d: &dyn Fn(&[f64; D]) -> f64| {
            let di = d(q);
            if di >= d0 || di <= 0.0 {
                return;
            }
            // d/dq ½η(1/d − 1/d₀)² = −η (1/d − 1/d₀) / d² ∇d
            let f = -self.eta * (1.0 / di - 1.0 / d0) / (di * di);
            for k in 0..D {
                let mut a = *q;
                let mut b = *q;
                a[k] += h;
                b[k] -= h;
                g[k] += f * (d(&a) - d(&b)) / (2.0 * h);
            }
        };
        add(&|x| -w.workspace.truth.signed_distance(x));
        for o in &w.obstacles {
            add(&|x| o.truth.signed_distance(x));
        }
        g
    }
}

impl<const D: usize> Planner<D> for Apf {
    fn name(&self) -> &'static str {
        "apf"
    }

    fn params(&self) -> Vec<Param> {
        vec![
            Param {
                name: "zeta",
                value: self.zeta,
                doc: "attraction gain",
            },
            Param {
                name: "eta",
                value: self.eta,
                doc: "repulsion gain",
            },
            Param {
                name: "influence",
                value: self.influence,
                doc: "influence distance d0, fraction of the box's diagonal",
            },
            Param {
                name: "step",
                value: self.step,
                doc: "descent step, fraction of the box's diagonal",
            },
            Param {
                name: "patience",
                value: self.patience as f64,
                doc: "steps without a closer approach before the descent is stalled",
            },
        ]
    }

    fn solve(&self, p: &Problem<D>, stop: Termination, _seed: u64) -> Plan<D> {
        let mut clock = Clock::start(stop);
        let c = Checker::new(p);
        if let Some(s) = p.check_endpoints(&c) {
            return Plan::fail(s, &clock);
        }
        let ext = p.extent();
        let (d0, step, h) = (self.influence * ext, self.step * ext, 1e-7 * ext);
        let mut q = p.start;
        let mut path = vec![q];
        let (mut best, mut best_at, mut since) = (dist(&q, &p.goal), 0usize, 0usize);
        loop {
            let to_goal = dist(&q, &p.goal);
            if to_goal <= p.tolerance {
                return Plan::with_path(Status::Exact, path, &clock);
            }
            if to_goal <= step && c.segment_valid(&q, &p.goal) {
                path.push(p.goal);
                return Plan::with_path(Status::Exact, path, &clock);
            }
            if clock.tick() {
                break;
            }
            let g = self.gradient(p, &q, d0, h);
            let n = g.iter().map(|x| x * x).sum::<f64>().sqrt();
            if !(n > 1e-12) {
                break; // a critical point of U away from the goal: stalled
            }
            let mut s = step;
            let next = loop {
                let t: [f64; D] = std::array::from_fn(|i| q[i] - s * g[i] / n);
                if c.segment_valid(&q, &t) {
                    break Some(t);
                }
                s *= 0.5;
                if s < 1e-6 * step {
                    break None;
                }
            };
            let Some(t) = next else { break };
            q = t;
            path.push(q);
            let d = dist(&q, &p.goal);
            if d < best - 1e-3 * step {
                (best, best_at, since) = (d, path.len() - 1, 0);
            } else {
                since += 1;
                if since > self.patience {
                    break;
                }
            }
        }
        path.truncate(best_at + 1);
        let timed_out = clock.iterations > stop.iterations || clock.elapsed() > stop.time_s;
        if path.len() < 2 && timed_out {
            return Plan::fail(Status::Timeout, &clock);
        }
        Plan::with_path(Status::Approximate, path, &clock)
    }
}
