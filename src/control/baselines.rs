//! Every attitude controller natmo compares, on the same plant, reference and feed-forward.
//!
//! All share the paper's feed-forward ([`feedforward`]), so that with `u = u_ff + τ` the
//! error obeys `M ė = −J(e) M e + τ`, and differ only in the feedback `τ` (stiffness `k_p`
//! and damping `K₂` from the satellite). The small-angle stiffness is `k_p/2` per radian for
//! the trace, quaternion and Euler controllers; for `modified_trace` and `hybrid` it is the
//! matrix `k_p (tr P·I − P)/c`, `k_p/2` about P's first eigenvector and less about the
//! other two (`docs/theory.md`, "Satellite attitude on SO(3)"):
//!
//! | name | `τ` | known weakness |
//! | --- | --- | --- |
//! | `modified_trace` | `−K₂e − k_p dφ_T(E)` (the paper) | none: almost global (Theorem 1) |
//! | `trace` | `−K₂e − k_p vee(E − Eᵀ)/4` (Meyer; P = I) | not Morse: a whole surface of half turns is critical |
//! | `lee` | Lee 2010's moment `−(k_p/2) e_R − K₂e + r×Mr − M(r×Eᵀd − Eᵀḋ)` | the same potential as `trace` |
//! | `quaternion_fixed` | `−k_p q_v − K₂e`, `q` the continuous lift of E | unwinding: `q = −1` is repelling |
//! | `quaternion_switch` | `−k_p sign(q_w) q_v − K₂e` (memoryless) | chatters under noise near `q_w = 0` |
//! | `quaternion_hybrid` | `−k_p h q_v − K₂e`, `h` flips when `h q_w < −δ` (Mayhew–Sanfelice–Teel) | bounded unwinding of starts with `q_w ∈ (−δ, 0)` (h = 1 at the start) |
//! | `euler` | `−(k_p/2)·(roll, pitch, yaw)(E) − K₂e` (Z-Y-X) | the chart is singular at pitch ±90° and cut at ±180° |
//! | `hybrid` | `−K₂e − k_p dV_q(E)`, `q` switched with hysteresis in a synergistic warped-modified-trace family | none (robustly global) |

use serde::Serialize;

use super::attitude::{ReferenceSample, error_coordinates, feedforward};
use super::synergistic::SynergisticFamily;
use crate::nav::so3::ModifiedTrace;
use crate::so3::{Mat3, Vec3, euler_zyx, rotation_to_quat, vee};

/// The controllers by name (docs/interface.md `--controllers`; `lee` and `quaternion_hybrid` are
/// extensions).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerName {
    /// The paper's modified trace.
    ModifiedTrace,
    /// Meyer's plain trace (P = I).
    Trace,
    /// Lee's geometric moment (same potential as `trace`).
    Lee,
    /// Quaternion PD with a fixed sign.
    QuaternionFixed,
    /// Quaternion PD with the memoryless sign switch.
    QuaternionSwitch,
    /// Quaternion PD with hysteresis (Mayhew–Sanfelice–Teel 2011).
    QuaternionHybrid,
    /// Euler-angle PD.
    Euler,
    /// Hysteresis switching in a synergistic family of warped modified traces.
    Hybrid,
}

impl ControllerName {
    /// The six of the contract, in its order (the census default).
    pub const CONTRACT: [ControllerName; 6] = [
        ControllerName::ModifiedTrace,
        ControllerName::Trace,
        ControllerName::QuaternionFixed,
        ControllerName::QuaternionSwitch,
        ControllerName::Euler,
        ControllerName::Hybrid,
    ];
    /// All of them.
    pub const ALL: [ControllerName; 8] = [
        ControllerName::ModifiedTrace,
        ControllerName::Trace,
        ControllerName::Lee,
        ControllerName::QuaternionFixed,
        ControllerName::QuaternionSwitch,
        ControllerName::QuaternionHybrid,
        ControllerName::Euler,
        ControllerName::Hybrid,
    ];

    /// The name on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            ControllerName::ModifiedTrace => "modified_trace",
            ControllerName::Trace => "trace",
            ControllerName::Lee => "lee",
            ControllerName::QuaternionFixed => "quaternion_fixed",
            ControllerName::QuaternionSwitch => "quaternion_switch",
            ControllerName::QuaternionHybrid => "quaternion_hybrid",
            ControllerName::Euler => "euler",
            ControllerName::Hybrid => "hybrid",
        }
    }

    /// Parse a name.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == s)
    }
}

/// The discrete memory a controller carries between steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Memory {
    /// The continuous lift of `E` to a unit quaternion (kept up to date by the quaternion
    /// controllers only).
    pub quat: [f64; 4],
    /// The quaternion sign `h ∈ {−1, 1}` (switch and hysteresis controllers).
    pub h: f64,
    /// The active member of the synergistic family (`hybrid`).
    pub member: usize,
    /// The last Euler angles (`euler`, to count chart jumps).
    pub euler: Vec3,
}

/// A controller with its gains.
#[derive(Clone, Debug)]
pub struct Controller {
    /// Which one.
    pub name: ControllerName,
    inertia: Mat3,
    damping: Mat3,
    stiffness: f64,
    potential: ModifiedTrace,
    plain: ModifiedTrace,
    family: Option<SynergisticFamily>,
    /// Hysteresis of the synergistic switch (in units of `V`).
    pub synergy_hysteresis: f64,
    /// Hysteresis `δ` of the quaternion hybrid (Mayhew–Sanfelice–Teel use 0.4).
    pub quaternion_hysteresis: f64,
}

fn align(q: [f64; 4], to: &[f64; 4]) -> [f64; 4] {
    let dot: f64 = q.iter().zip(to).map(|(a, b)| a * b).sum();
    if dot < 0.0 { q.map(|v| -v) } else { q }
}

fn sign(x: f64) -> f64 {
    if x < 0.0 { -1.0 } else { 1.0 }
}

impl Controller {
    /// A controller on a plant of inertia `inertia`, with damping `K₂`, stiffness `k_p` and
    /// modified-trace potential `potential`. `family` is needed by `hybrid` only.
    pub fn new(
        name: ControllerName,
        inertia: &Mat3,
        damping: &Mat3,
        stiffness: f64,
        potential: &ModifiedTrace,
        family: Option<&SynergisticFamily>,
    ) -> Self {
        let family = family.cloned();
        let synergy_hysteresis = family.as_ref().map_or(0.0, |f| 0.5 * f.gap());
        Controller {
            name,
            inertia: *inertia,
            damping: *damping,
            stiffness,
            potential: potential.clone(),
            plain: ModifiedTrace::plain(),
            family,
            synergy_hysteresis,
            quaternion_hysteresis: 0.4,
        }
    }

    /// The potential `φ_T` of the satellite.
    pub fn potential(&self) -> &ModifiedTrace {
        &self.potential
    }

    /// The memory at the start, from the measured error attitude `e_mat`; of its two
    /// quaternions the continuous lift starts from the one nearer `lift` (`[1, 0, 0, 0]` for
    /// `q_w ≥ 0`).
    pub fn init(&self, e_mat: &Mat3, lift: &[f64; 4]) -> Memory {
        let q = align(rotation_to_quat(e_mat), lift);
        let member = match (&self.family, self.name) {
            (Some(f), ControllerName::Hybrid) => f.switch(0, e_mat, self.synergy_hysteresis),
            _ => 0,
        };
        let h = match self.name {
            ControllerName::QuaternionSwitch => sign(q[0]),
            _ => 1.0,
        };
        Memory {
            quat: q,
            h,
            member,
            euler: euler_zyx(e_mat),
        }
    }

    /// The discrete update at a sampling instant, from the measured `e_mat`. Returns whether
    /// the controller switched (changed `h` or member; for `euler`, whether its chart jumped
    /// by more than 90° in one step).
    pub fn update(&self, mem: &mut Memory, e_mat: &Mat3) -> bool {
        let quaternion = matches!(
            self.name,
            ControllerName::QuaternionFixed
                | ControllerName::QuaternionSwitch
                | ControllerName::QuaternionHybrid
        );
        if quaternion {
            mem.quat = align(rotation_to_quat(e_mat), &mem.quat);
        }
        let qw = mem.quat[0];
        match self.name {
            ControllerName::QuaternionSwitch => {
                let h = sign(qw);
                let switched = h != mem.h;
                mem.h = h;
                switched
            }
            ControllerName::QuaternionHybrid if mem.h * qw < -self.quaternion_hysteresis => {
                mem.h = sign(qw);
                true
            }
            ControllerName::Hybrid => match &self.family {
                Some(f) => {
                    let m = f.switch(mem.member, e_mat, self.synergy_hysteresis);
                    let switched = m != mem.member;
                    mem.member = m;
                    switched
                }
                None => false,
            },
            ControllerName::Euler => {
                let a = euler_zyx(e_mat);
                let jump = (a - mem.euler).amax() > std::f64::consts::FRAC_PI_2;
                mem.euler = a;
                jump
            }
            _ => false,
        }
    }

    /// Whether the memory is on the branch that the identity attracts (false for a
    /// quaternion lift sitting at `q = −1` with a fixed sign `h = +1`).
    pub fn on_goal_branch(&self, mem: &Memory) -> bool {
        match self.name {
            ControllerName::QuaternionFixed => mem.quat[0] > 0.0,
            ControllerName::QuaternionHybrid => mem.h * mem.quat[0] > 0.0,
            _ => true,
        }
    }

    /// The body torque `u` (N·m) at measured attitude `r_mat`, body rate `rate` and
    /// reference sample `reference`, with memory `mem`.
    pub fn torque(
        &self,
        mem: &Memory,
        r_mat: &Mat3,
        rate: &Vec3,
        reference: &ReferenceSample,
    ) -> Vec3 {
        let (e_mat, e) = error_coordinates(r_mat, rate, reference);
        let kp = self.stiffness;
        if self.name == ControllerName::Lee {
            let etd = e_mat.transpose() * reference.rate;
            let etdd = e_mat.transpose() * reference.rate_dot;
            return -vee(&e_mat) * (0.5 * kp) - self.damping * e
                + rate.cross(&(self.inertia * rate))
                - self.inertia * (rate.cross(&etd) - etdd);
        }
        let ff = feedforward(&self.inertia, rate, &e_mat, &e, reference);
        let fb = match self.name {
            ControllerName::ModifiedTrace => self.potential.differential(&e_mat) * kp,
            ControllerName::Trace => self.plain.differential(&e_mat) * kp,
            ControllerName::QuaternionFixed
            | ControllerName::QuaternionSwitch
            | ControllerName::QuaternionHybrid => {
                let q = align(rotation_to_quat(&e_mat), &mem.quat);
                let h = match self.name {
                    ControllerName::QuaternionFixed => 1.0,
                    ControllerName::QuaternionSwitch => sign(q[0]),
                    _ => mem.h,
                };
                Vec3::new(q[1], q[2], q[3]) * (h * kp)
            }
            ControllerName::Euler => euler_zyx(&e_mat) * (0.5 * kp),
            ControllerName::Hybrid => match &self.family {
                Some(f) => f.value_and_differential(mem.member, &e_mat).1 * kp,
                None => self.potential.differential(&e_mat) * kp,
            },
            ControllerName::Lee => Vec3::zeros(),
        };
        ff - self.damping * e - fb
    }
}
