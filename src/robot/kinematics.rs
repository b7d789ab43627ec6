//! Forward kinematics and geometric Jacobians.
//!
//! Frames: `base_from_link[i]` maps coordinates in link `i`'s frame to the base frame. A
//! joint's frame is its URDF `<origin>` in the parent link's frame; the child link's frame
//! is the joint frame moved by `θ` about (revolute) or along (prismatic) the joint axis.
//!
//! The geometric Jacobian `J(q)` of a point `p` fixed in a link is 6×n with the linear rows
//! first: `[ṗ; ω] = J q̇`, both in base-frame coordinates (`ω` the link's angular velocity).

use nalgebra::{Isometry3, Matrix6xX, Point3, Translation3, UnitQuaternion, Vector3};

use super::{Arm, JointKind};
use crate::scalar::Scalar;

impl Arm {
    /// `base_from_link` for every link at `q` (`q.len() == self.n()`, not checked).
    pub fn forward(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        let mut out = Vec::with_capacity(self.links.len());
        self.forward_into(q, &mut out);
        out
    }

    /// [`Arm::forward`] into a reused buffer.
    pub fn forward_into(&self, q: &[f64], out: &mut Vec<Isometry3<f64>>) {
        out.clear();
        for l in &self.links {
            let parent = match l.parent {
                Some(p) => out[p] * l.parent_from_joint,
                None => Isometry3::identity(),
            };
            let t = l.drive.theta(q);
            let pose = match l.kind {
                JointKind::Fixed => parent,
                JointKind::Revolute | JointKind::Continuous => {
                    parent * UnitQuaternion::from_axis_angle(&l.axis, t)
                }
                JointKind::Prismatic => parent * Translation3::from(l.axis.into_inner() * t),
            };
            out.push(pose);
        }
    }

    /// Origin of the end-effector link in the base frame, m.
    pub fn ee_position(&self, q: &[f64]) -> Vector3<f64> {
        self.forward(q)[self.ee].translation.vector
    }

    /// The geometric Jacobian of the base-frame point `point` rigidly attached to link
    /// `link`, from the frames of [`Arm::forward`]. See the module documentation.
    pub fn jacobian(
        &self,
        frames: &[Isometry3<f64>],
        link: usize,
        point: &Point3<f64>,
    ) -> Matrix6xX<f64> {
        let mut j = Matrix6xX::zeros(self.n());
        self.jacobian_into(frames, link, point, &mut j);
        j
    }

    /// [`Arm::jacobian`] into a reused 6×n matrix (overwritten).
    pub fn jacobian_into(
        &self,
        frames: &[Isometry3<f64>],
        link: usize,
        point: &Point3<f64>,
        j: &mut Matrix6xX<f64>,
    ) {
        j.fill(0.0);
        let mut k = link;
        loop {
            let l = &self.links[k];
            if let Some((d, g)) = l.drive.gear() {
                let f = &frames[k];
                let a = f.rotation * l.axis.into_inner();
                if l.kind == JointKind::Prismatic {
                    for r in 0..3 {
                        j[(r, d)] += g * a[r];
                    }
                } else {
                    let v = a.cross(&(point.coords - f.translation.vector));
                    for r in 0..3 {
                        j[(r, d)] += g * v[r];
                        j[(r + 3, d)] += g * a[r];
                    }
                }
            }
            match l.parent {
                Some(p) => k = p,
                None => break,
            }
        }
    }

    /// The end-effector origin and its Jacobian (6×n) at `q`.
    pub fn ee_jacobian(&self, q: &[f64]) -> (Vector3<f64>, Matrix6xX<f64>) {
        let frames = self.forward(q);
        let p = Point3::from(frames[self.ee].translation.vector);
        (p.coords, self.jacobian(&frames, self.ee, &p))
    }

    /// The chain of links from the root to `link`, root first.
    pub fn chain(&self, link: usize) -> Vec<usize> {
        let mut c = vec![link];
        while let Some(p) = self.links[*c.last().unwrap_or(&0)].parent {
            c.push(p);
        }
        c.reverse();
        c
    }

    /// The base-frame position of the point `point_in_link` of link `link`, with whatever
    /// derivatives the scalar type carries (jets give exact gradients and Hessians in `q`).
    /// `chain` is [`Arm::chain`]`(link)`.
    pub fn point_generic<T: Scalar>(
        &self,
        q: &[T],
        chain: &[usize],
        point_in_link: [f64; 3],
    ) -> [T; 3] {
        let mut r: [[T; 3]; 3] = std::array::from_fn(|i| {
            std::array::from_fn(|j| T::cst(if i == j { 1.0 } else { 0.0 }))
        });
        let mut p = [T::cst(0.0); 3];
        for &k in chain {
            let l = &self.links[k];
            if l.parent.is_some() {
                let o = &l.parent_from_joint;
                let t = o.translation.vector;
                p = std::array::from_fn(|i| {
                    p[i] + r[i][0] * t[0] + r[i][1] * t[1] + r[i][2] * t[2]
                });
                let c = o.rotation.to_rotation_matrix();
                let c = c.matrix();
                r = std::array::from_fn(|i| {
                    std::array::from_fn(|j| {
                        r[i][0] * c[(0, j)] + r[i][1] * c[(1, j)] + r[i][2] * c[(2, j)]
                    })
                });
            }
            let theta = match l.drive {
                super::Drive::Fixed => continue,
                super::Drive::Dof(d) => q[d],
                super::Drive::Mimic {
                    dof,
                    multiplier,
                    offset,
                } => q[dof] * multiplier + offset,
            };
            let a = l.axis.into_inner();
            if l.kind == JointKind::Prismatic {
                p = std::array::from_fn(|i| {
                    p[i] + (r[i][0] * a[0] + r[i][1] * a[1] + r[i][2] * a[2]) * theta
                });
            } else {
                // Rodrigues: Rot = I + sinθ K + (1 − cosθ) K².
                let x = theta.re();
                let (s, co) = (x.sin(), x.cos());
                let sin = theta.chain(s, co, -s);
                let vers = theta.chain(1.0 - co, s, co);
                let k = [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]];
                let rot: [[T; 3]; 3] = std::array::from_fn(|i| {
                    std::array::from_fn(|j| {
                        let k2 = k[i][0] * k[0][j] + k[i][1] * k[1][j] + k[i][2] * k[2][j];
                        sin * k[i][j] + vers * k2 + if i == j { 1.0 } else { 0.0 }
                    })
                });
                r = std::array::from_fn(|i| {
                    std::array::from_fn(|j| {
                        r[i][0] * rot[0][j] + r[i][1] * rot[1][j] + r[i][2] * rot[2][j]
                    })
                });
            }
        }
        let v = point_in_link;
        std::array::from_fn(|i| p[i] + r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
    }
}
