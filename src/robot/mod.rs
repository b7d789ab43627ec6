//! Robot arms from URDF: the kinematic tree, forward kinematics and Jacobians, the mass
//! matrix and the bias and gravity torques, and link collision shapes.
//!
//! Frames and units: every pose is in the robot's base frame (the root link's frame), in
//! metres and radians; masses in kg, inertias in kg·m², torques in N·m (N for prismatic
//! joints). Gravity is `(0, 0, −9.81)` m/s² in the base frame unless stated otherwise.
//!
//! A configuration `q` has one coordinate per *degree of freedom* ([`Arm::dofs`]), in the
//! order the URDF declares the movable, non-mimic joints. A mimic joint follows its leader:
//! `θ = multiplier · q_leader + offset`.

pub mod collision;
pub mod config;
pub mod dynamics;
pub mod kinematics;
pub mod urdf;

use std::path::PathBuf;

use nalgebra::{Isometry3, Matrix3, Unit, Vector3};

pub use urdf::{Fault, LoadOptions, RobotError, load, parse};

/// Why an arm refuses a request about its links or joints (an end-effector name, a
/// configuration from outside).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ArmError {
    /// [`Arm::set_ee`]: no link of that name.
    #[error("--ee {name}: no such link (links: {})", links.join(", "))]
    NoSuchLink {
        /// The name asked for.
        name: String,
        /// The arm's links, in order.
        links: Vec<String>,
    },
    /// [`Arm::check_q`]: not one value per joint.
    #[error(
        "{what}: {given} values given, the arm has {} joints ({})",
        joints.len(),
        joints.join(", ")
    )]
    Length {
        /// What the values are (`--q`, a request field).
        what: String,
        /// How many were given.
        given: usize,
        /// The joints (degrees of freedom), in order.
        joints: Vec<String>,
    },
    /// [`Arm::check_q`]: a value is NaN or infinite.
    #[error("{what}: value {} ({joint}) is not finite", index + 1)]
    NotFinite {
        /// What the values are.
        what: String,
        /// The value's index (0-based; the message counts from 1).
        index: usize,
        /// Its joint.
        joint: String,
    },
}

/// Standard gravity in the base frame, m/s².
pub const GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// The kind of a joint of the tree (floating, planar and spherical joints are rejected).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, with limits.
    Revolute,
    /// Rotation about the axis, unlimited.
    Continuous,
    /// Translation along the axis.
    Prismatic,
    /// Welded.
    Fixed,
}

impl JointKind {
    /// The URDF name.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
        }
    }
    /// Whether the joint rotates.
    pub fn is_rotary(self) -> bool {
        matches!(self, JointKind::Revolute | JointKind::Continuous)
    }
}

/// What sets a joint's coordinate `θ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drive {
    /// No coordinate (fixed joint, or the root link).
    Fixed,
    /// `θ = q[i]`.
    Dof(usize),
    /// `θ = multiplier · q[dof] + offset`.
    Mimic {
        /// The leader's degree of freedom.
        dof: usize,
        /// Gear ratio.
        multiplier: f64,
        /// Offset, rad or m.
        offset: f64,
    },
}

impl Drive {
    /// `(dof, dθ/dq_dof)` for a moving joint.
    #[inline]
    pub fn gear(self) -> Option<(usize, f64)> {
        match self {
            Drive::Fixed => None,
            Drive::Dof(i) => Some((i, 1.0)),
            Drive::Mimic {
                dof, multiplier, ..
            } => Some((dof, multiplier)),
        }
    }
    /// `θ(q)`.
    #[inline]
    pub fn theta(self, q: &[f64]) -> f64 {
        match self {
            Drive::Fixed => 0.0,
            Drive::Dof(i) => q[i],
            Drive::Mimic {
                dof,
                multiplier,
                offset,
            } => multiplier * q[dof] + offset,
        }
    }
}

/// A degree of freedom: one movable, non-mimic joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Dof {
    /// The joint's name.
    pub name: String,
    /// Its kind (revolute, continuous or prismatic).
    pub kind: JointKind,
    /// Lower limit (rad or m); `−∞` when unbounded.
    pub lower: f64,
    /// Upper limit (rad or m); `+∞` when unbounded.
    pub upper: f64,
    /// The link this joint moves.
    pub link: usize,
}

impl Dof {
    /// Whether both limits are finite.
    pub fn bounded(&self) -> bool {
        self.lower.is_finite() && self.upper.is_finite()
    }
}

/// Mass properties of a link, in the link frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertial {
    /// Mass, kg (> 0).
    pub mass: f64,
    /// Centre of mass in the link frame, m.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in link-frame axes, kg·m² (symmetric
    /// positive semidefinite; zero for a point mass).
    pub inertia: Matrix3<f64>,
}

/// A collision primitive of a link, in the link frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// A box with these half extents, m.
    Cuboid {
        /// Half extents along x, y, z.
        half_extents: Vector3<f64>,
    },
    /// A cylinder about the z axis, centred at the origin.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Length, m.
        length: f64,
    },
    /// A capsule about the z axis: `length` between the centres of its end spheres.
    Capsule {
        /// Radius, m.
        radius: f64,
        /// Length of the cylindrical part, m.
        length: f64,
    },
    /// A ball.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// A mesh file (STL or OBJ), resolved to a path that exists.
    Mesh {
        /// The resolved file.
        path: PathBuf,
        /// Scale per axis.
        scale: Vector3<f64>,
    },
}

/// One collision element of a link.
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionGeom {
    /// Pose of the geometry in the link frame.
    pub link_from_geom: Isometry3<f64>,
    /// The shape.
    pub geometry: Geometry,
}

/// A link with the joint that connects it to its parent.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// The link's name.
    pub name: String,
    /// The parent link (`None` for the root); always a smaller index.
    pub parent: Option<usize>,
    /// The joint to the parent (empty for the root).
    pub joint: String,
    /// Its kind (`Fixed` for the root).
    pub kind: JointKind,
    /// The joint frame at `θ = 0` in the parent link's frame (the URDF `<origin>`).
    pub parent_from_joint: Isometry3<f64>,
    /// Unit joint axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// What moves the joint.
    pub drive: Drive,
    /// Mass properties (`None` for a massless frame).
    pub inertial: Option<Inertial>,
    /// Collision geometry.
    pub collision: Vec<CollisionGeom>,
    /// Visual geometry that can be drawn (primitives, STL/OBJ meshes), for pictures.
    pub visual: Vec<CollisionGeom>,
}

/// A serial or branched arm: a tree of links with a fixed base. See the module docs.
#[derive(Clone, Debug, PartialEq)]
pub struct Arm {
    /// The robot's name (URDF `name`).
    pub name: String,
    /// Links in topological order: the root first, every parent before its children.
    pub links: Vec<Link>,
    /// The degrees of freedom, in URDF order.
    pub dofs: Vec<Dof>,
    /// The end-effector link.
    pub ee: usize,
    /// Things that were accepted but are worth knowing (skipped degenerate shapes, ...).
    pub notes: Vec<String>,
}

impl Arm {
    /// Number of degrees of freedom.
    pub fn n(&self) -> usize {
        self.dofs.len()
    }

    /// The index of a link by name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// The links without children.
    pub fn leaves(&self) -> Vec<usize> {
        (0..self.links.len())
            .filter(|&i| !self.links.iter().any(|l| l.parent == Some(i)))
            .collect()
    }

    /// The default end effector: the leaf at the end of the longest chain of movable joints
    /// (revolute, continuous, prismatic; mimic joints count, they move the link) from the
    /// root. Ties go to the leaf with more joints in all (fixed ones included), then to the
    /// leaf whose name sorts first. FK needs no end effector; this one is what `ee` reports
    /// unless `--ee` or the `.arm.toml` names another.
    pub fn default_ee(&self) -> usize {
        let depth = |mut i: usize| {
            let (mut movable, mut all) = (0usize, 0usize);
            while let Some(p) = self.links[i].parent {
                all += 1;
                if self.links[i].kind != JointKind::Fixed {
                    movable += 1;
                }
                i = p;
            }
            (movable, all)
        };
        self.leaves()
            .into_iter()
            .max_by(|&a, &b| {
                depth(a)
                    .cmp(&depth(b))
                    .then_with(|| self.links[b].name.cmp(&self.links[a].name))
            })
            .unwrap_or(0)
    }

    /// Whether link `a` is `b` or one of its ancestors.
    pub fn is_ancestor(&self, a: usize, mut b: usize) -> bool {
        loop {
            if a == b {
                return true;
            }
            match self.links[b].parent {
                Some(p) => b = p,
                None => return false,
            }
        }
    }

    /// Select the end-effector link by name.
    pub fn set_ee(&mut self, name: &str) -> Result<(), ArmError> {
        self.ee = self.link_index(name).ok_or_else(|| ArmError::NoSuchLink {
            name: name.to_string(),
            links: self.link_names().into_iter().map(str::to_string).collect(),
        })?;
        Ok(())
    }

    /// All link names, in order.
    pub fn link_names(&self) -> Vec<&str> {
        self.links.iter().map(|l| l.name.as_str()).collect()
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.links
            .iter()
            .filter_map(|l| l.inertial)
            .map(|i| i.mass)
            .sum()
    }

    /// The midpoint of the joint box, with 0 for unbounded coordinates.
    pub fn home(&self) -> Vec<f64> {
        self.dofs
            .iter()
            .map(|d| {
                if d.bounded() {
                    0.5 * (d.lower + d.upper)
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Check a configuration's length and values (for input from outside).
    pub fn check_q(&self, q: &[f64], what: &str) -> Result<(), ArmError> {
        if q.len() != self.n() {
            return Err(ArmError::Length {
                what: what.to_string(),
                given: q.len(),
                joints: self.dofs.iter().map(|d| d.name.clone()).collect(),
            });
        }
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(ArmError::NotFinite {
                what: what.to_string(),
                index: i,
                joint: self.dofs[i].name.clone(),
            });
        }
        Ok(())
    }
}
