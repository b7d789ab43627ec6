//! A reference governor for the navigation function under actuation limits (the idea of
//! Arslan & Koditschek 2017 and of the explicit reference governor of Garone & Nicotra 2016,
//! written here for the unit mass with a sample-and-hold reference).
//!
//! The robot does not follow `−∇φ` itself. It is held by a critically damped spring to a
//! reference point `v`, `u = −k(q − v) − 2√k q̇`, and the reference moves down the
//! navigation function — only as fast as the robot's state leaves room for.
//!
//! **The safe level.** With `v` fixed the spring's energy `V = ½|q̇|² + ½k|q − v|²` obeys
//! `V̇ = −2√k |q̇|² ≤ 0`. On the level set `{V ≤ Γ}`: `|q − v| ≤ √(2Γ/k)`, `|q̇| ≤ √(2Γ)` and
//! `|u| ≤ k|q − v| + 2√k|q̇| ≤ 3√k·√(2Γ)`. So with `d(v)` the clearance of `v` to the true
//! shapes (parry), every state with
//!
//! `V ≤ Γ(v) = min(a_max²/(18k), v_max²/2, ½k(m·d(v))²)`, `m = 0.9`,
//!
//! has `|u| ≤ a_max`, `|q̇| ≤ v_max` and `q` in the free ball of radius `m·d(v)` around `v`.
//! The stiffness goes with the reference: `k(v) = a_max/(3m·d(v))` makes the acceleration and
//! clearance terms equal (the largest `Γ`), kept within `[k₀, 100k₀]`,
//! `k₀ = (a_max/(3v_max))²` (below `k₀` the speed term binds).
//!
//! **The governor.** The reference is held for a period `T` and then moved, by at most
//! `T·v_max` (less within the braking distance `v_max²/(2a_max)` of the goal), along
//! `−∇φ(v)`; a move is accepted only if `φ` decreases and the state *at that instant* lies in
//! the new reference's safe level, `V(q, q̇; v', k(v')) ≤ Γ(v')`; otherwise it is halved, up to twelve
//! times, and else the reference waits. Between moves `V` does not rise and `Γ(v)` does not
//! change, so the invariant `V ≤ Γ(v)` holds at every instant from the start (at rest,
//! `v = q₀`, `V = 0`): **the limits and freedom from contact hold by construction, with no
//! clipping and no sampled bound**. `φ(v)` decreases at every accepted move, so the reference
//! follows the gradient's descent to a critical point of φ, which for a navigation function is
//! the destination from almost every start; that the robot gets there within a given time is
//! measured, not proved (the governor slows down where the clearance is small).
//!
//! A kick (a disturbed run) can throw the state
//! out of the safe level; the reference then waits until the damping brings it back, and
//! the guarantee resumes from there.
//!
//! **Assumptions.** As for the laws of [`crate::control::limited`], the guarantee is about the
//! exact loop: a unit mass `q̈ = u` with no model error, the spring's command evaluated
//! continuously at the current state (no delay), only the *reference* held between moves.
//! [`Governor::run`] integrates that loop (every integrator stage evaluates the spring). A
//! sampled-data implementation that also holds the *command* for a period `Δt` does not keep
//! the invariant exactly: from rest at `q − v = e₀`, the held command `u = −k e₀` gives
//! `q̇ = uτ`, `q − v = e₀(1 − kτ²/2)` and `V(τ) = V(0)(1 + k²τ⁴/4)`, a rise where the
//! continuous law has `V̇ = −2√k|q̇|² ≤ 0` ([`held_command_energy`] is that formula, checked
//! against a held-command integration in the tests). The level then needs a margin of that
//! order (for `a_max = v_max = 1` the stiffest spring is `100k₀ ≈ 11.1`, and at `Δt = 10 ms`
//! `k²Δt⁴/4 ≈ 3·10⁻⁷`); natmo does not serve the governor (a query has no reference to hold),
//! so no such loop runs here.

use super::Run;
use super::point_mass::{Kick, Leg, Motion, Observer, SimOptions};
use crate::control::point::{PointControl, PointFeedback};
use crate::nav::NavigationFunction;
use crate::world::Actuation;

/// The governed law of one navigation function (see the module documentation).
pub struct Governor<'a, const D: usize, N: ?Sized> {
    /// The navigation function.
    pub nav: &'a N,
    /// The clearance of a point to the true shapes.
    pub clearance: &'a (dyn Fn(&[f64; D]) -> f64 + Sync),
    /// The softest spring, `k₀ = (a_max/(3 v_max))²`, at which the acceleration and speed
    /// terms of `Γ` bind together.
    pub k0: f64,
    /// The acceleration limit.
    pub a_max: f64,
    /// The speed limit.
    pub v_max: f64,
    /// The hold period `T`, s.
    pub period_s: f64,
    /// The fraction `m` of the reference's clearance the robot may use.
    pub margin: f64,
}

/// The spring to a held reference.
struct Spring<'a, const D: usize, N: ?Sized> {
    nav: &'a N,
    v: [f64; D],
    k: f64,
    d: f64,
    phi_v: f64,
}

impl<const D: usize, N: NavigationFunction<D> + ?Sized> PointFeedback<D> for Spring<'_, D, N> {
    fn feedback(&self, q: &[f64; D], dq: &[f64; D]) -> Result<Option<PointControl<D>>, String> {
        let u = std::array::from_fn(|i| -self.k * (q[i] - self.v[i]) - self.d * dq[i]);
        // φ of the robot where it is defined (the observer plots it), else the reference's.
        let phi = self.nav.value(q);
        Ok(Some(PointControl {
            u,
            phi: if phi.is_finite() { phi } else { self.phi_v },
        }))
    }
}

/// `V(τ)/V(0)` for the spring of stiffness `k` started from rest with its command held (not
/// re-evaluated) for `τ` seconds: `1 + k²τ⁴/4` (module documentation, *Assumptions*).
pub fn held_command_energy(k: f64, tau: f64) -> f64 {
    1.0 + 0.25 * k * k * tau.powi(4)
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

impl<'a, const D: usize, N: NavigationFunction<D> + ?Sized> Governor<'a, D, N> {
    /// The governor under `limits` (both must be set: see
    /// [`crate::planner::execute::resolve`]), `None` if one is missing or not positive.
    pub fn new(
        nav: &'a N,
        clearance: &'a (dyn Fn(&[f64; D]) -> f64 + Sync),
        limits: Actuation,
    ) -> Option<Self> {
        let (a, v) = (limits.acceleration?, limits.speed?);
        if !(a > 0.0 && v > 0.0 && a.is_finite() && v.is_finite()) {
            return None;
        }
        let k0 = (a / (3.0 * v)).powi(2);
        Some(Governor {
            nav,
            clearance,
            k0,
            a_max: a,
            v_max: v,
            // A tenth of the softest spring's time constant 1/√k₀, at most 50 ms.
            period_s: (0.1 / k0.sqrt()).min(0.05),
            margin: 0.9,
        })
    }

    /// The spring of a reference with clearance `c` (after the margin): the `k` that
    /// maximises `Γ` — `a_max²/(18k) = ½kc²` at `k = a_max/(3c)` — but no softer than `k₀`
    /// and no stiffer than `100 k₀`.
    pub fn stiffness(&self, c: f64) -> f64 {
        let k = if c > 0.0 {
            self.a_max / (3.0 * c)
        } else {
            f64::INFINITY
        };
        k.clamp(self.k0, 100.0 * self.k0)
    }

    /// `(Γ(v), k)`: the safe level of the reference `v` (0 where `v` touches a shape) with
    /// its spring's stiffness.
    pub fn level(&self, v: &[f64; D]) -> (f64, f64) {
        let c = (self.margin * (self.clearance)(v)).max(0.0);
        let k = self.stiffness(c);
        let l = (self.a_max * self.a_max / (18.0 * k))
            .min(0.5 * self.v_max * self.v_max)
            .min(0.5 * k * c * c);
        (l, k)
    }

    /// `V(q, q̇; v, k)`: the spring's energy.
    pub fn energy(&self, q: &[f64; D], dq: &[f64; D], v: &[f64; D], k: f64) -> f64 {
        let e2: f64 = (0..D).map(|i| (q[i] - v[i]).powi(2)).sum();
        0.5 * norm(dq).powi(2) + 0.5 * k * e2
    }

    /// The spring of `v` if the state lies in its safe level.
    fn admits(&self, q: &[f64; D], dq: &[f64; D], v: &[f64; D]) -> Option<f64> {
        let (l, k) = self.level(v);
        (l > 0.0 && self.energy(q, dq, v, k) <= l).then_some(k)
    }

    /// The next reference and its spring from `(v, k)` at the state `(q, q̇)`, towards
    /// `goal` (the same if it cannot move).
    pub fn next(
        &self,
        q: &[f64; D],
        dq: &[f64; D],
        (v, k): ([f64; D], f64),
        goal: &[f64; D],
    ) -> ([f64; D], f64) {
        let v = &v;
        let (l, _) = self.level(v);
        let e = self.energy(q, dq, v, k);
        if !(l > 0.0) || e >= l {
            return (*v, k);
        }
        let to_goal: [f64; D] = std::array::from_fn(|i| goal[i] - v[i]);
        let dist = norm(&to_goal);
        let brake = self.v_max * self.v_max / (2.0 * self.a_max);
        let mut step = self.period_s * self.v_max * (dist / brake).min(1.0);
        if dist <= step {
            if let Some(k1) = self.admits(q, dq, goal) {
                return (*goal, k1);
            }
            step = 0.5 * dist;
        }
        let (phi, g) = self.nav.gradient(v);
        let gn = norm(&g);
        if !(phi.is_finite() && gn.is_finite() && gn > 0.0) {
            return (*v, k);
        }
        for _ in 0..12 {
            let c: [f64; D] = std::array::from_fn(|i| v[i] - step * g[i] / gn);
            let pc = self.nav.value(&c);
            if pc.is_finite()
                && pc <= phi
                && let Some(k1) = self.admits(q, dq, &c)
            {
                return (c, k1);
            }
            step *= 0.5;
        }
        (*v, k)
    }

    /// A run from rest at `start` to `goal` under options `o` (their gains are not used:
    /// the spring's are), kicked by `kicks` (in time order); also the times of the kicks
    /// applied and the time of the last contact with a true shape (−∞ if none). The
    /// reference's path is reported to `reference` (one point per move).
    pub fn run(
        &self,
        start: &[f64; D],
        goal: [f64; D],
        o: &SimOptions,
        obs: &mut dyn Observer<D>,
        kicks: &[Kick<D>],
        reference: &mut dyn FnMut(f64, &[f64; D]),
    ) -> (Run, Vec<f64>, f64) {
        let spring = |v: [f64; D], k: f64| Spring {
            nav: self.nav,
            v,
            k,
            d: 2.0 * k.sqrt(),
            phi_v: self.nav.value(&v),
        };
        let mut v = (*start, self.level(start).1);
        let mut f = spring(v.0, v.1);
        let clearance: &dyn Fn(&[f64; D]) -> f64 = self.clearance;
        let mut m = match Motion::start(&f, goal, clearance, start, o, obs) {
            Ok(m) => m,
            Err(run) => return (*run, Vec::new(), f64::NEG_INFINITY),
        };
        reference(0.0, &v.0);
        let mut kicked_at = Vec::new();
        let mut next_kick = kicks.iter().filter(|k| k.t < o.max_time_s).peekable();
        while !m.is_over() && m.t < o.max_time_s {
            let mut until = (m.t + self.period_s).min(o.max_time_s);
            let kick_now = next_kick.peek().is_some_and(|k| k.t <= until);
            if kick_now && let Some(k) = next_kick.peek() {
                until = k.t.max(m.t);
            }
            if m.advance(&f, until, obs, &mut |_| false) != Leg::Until {
                break;
            }
            if kick_now && let Some(k) = next_kick.next() {
                m.kick(&f, &k.dv, obs);
                kicked_at.push(m.t);
            }
            let v1 = self.next(&m.q, &m.dq, v, &goal);
            if v1 != v {
                v = v1;
                f = spring(v.0, v.1);
                reference(m.t, &v.0);
            }
        }
        let last_contact = m.last_contact_s;
        (m.finish(), kicked_at, last_contact)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spring's energy `V = ½|q̇|² + ½k|q − v|²` (1-D, `v = 0`) after `t` seconds from
    /// rest at `e0`, integrated by RK4 with `n` steps; `held` holds the first command.
    fn spring_energy(k: f64, e0: f64, t: f64, n: usize, held: bool) -> f64 {
        let u0 = -k * e0;
        let acc = |x: f64, v: f64| {
            if held {
                u0
            } else {
                -k * x - 2.0 * k.sqrt() * v
            }
        };
        let (mut x, mut v) = (e0, 0.0);
        let h = t / n as f64;
        for _ in 0..n {
            let (k1x, k1v) = (v, acc(x, v));
            let (k2x, k2v) = (v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
            let (k3x, k3v) = (v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
            let (k4x, k4v) = (v + h * k3v, acc(x + h * k3x, v + h * k3v));
            x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        }
        0.5 * v * v + 0.5 * k * x * x
    }

    #[test]
    fn a_held_command_lifts_the_springs_energy_where_the_continuous_one_lowers_it() {
        for (k, e0, dt) in [(1.0, 0.3, 0.05), (11.1, 0.1, 0.01), (1111.0, 0.01, 0.001)] {
            let v0 = 0.5 * k * e0 * e0;
            let held = spring_energy(k, e0, dt, 200, true);
            let want = held_command_energy(k, dt) * v0;
            assert!(
                (held - want).abs() <= 1e-12 * v0,
                "k {k}: held {held}, formula {want}"
            );
            assert!(held > v0, "k {k}: the held command does not lift V");
            assert!(spring_energy(k, e0, dt, 200, false) < v0);
        }
    }
}
