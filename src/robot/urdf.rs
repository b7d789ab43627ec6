//! Loading a URDF (with urdf-rs 0.10) into an [`Arm`], with one-line errors that name the
//! file and the element: `robots/x.urdf: joint "elbow": child link "l3" is not defined`.
//!
//! Conventions and decisions:
//! - The tree needs exactly one root. A parent named `world` that the file never defines
//!   (Drake's convention) becomes that root.
//! - Floating, planar and spherical joints are rejected: an arm has a fixed base. A file
//!   without a movable joint (a single rigid body) is rejected too: there is nothing to
//!   control.
//! - Limits follow URDF 1.2: an omitted bound is unbounded (urdf-rs reads it as ±∞). A
//!   revolute or prismatic joint with `lower = upper` (older files omit `<limit>`, which
//!   reads as `0 0`) is taken as unbounded, not welded, and a note says so.
//! - A link whose `<inertial>` is all zero (or absent) is a massless frame. Otherwise the
//!   mass must be finite and positive and the inertia a finite symmetric positive
//!   semidefinite matrix satisfying the triangle inequalities; a zero inertia with a positive
//!   mass is a point mass.
//! - Every number (origins, masses, inertias, sizes, scales, finite limits, mimic factors)
//!   is at most 1e9 in magnitude, the world files' bound: beyond it gravity torques and
//!   mass matrices overflow.
//! - Only collision geometry is read; visual elements are ignored. A collision mesh must
//!   exist: `package://NAME/…` is looked up in the `--package-path NAME=DIR` entries, then in
//!   `ROS_PACKAGE_PATH`, then among the URDF folder's ancestors; relative paths are relative
//!   to the URDF's folder. Spheres, cylinders and capsules of radius 0 are skipped (noted).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use super::{Arm, CollisionGeom, Dof, Drive, Geometry, Inertial, JointKind, Link};
use crate::text::escape_controls;
use crate::world::build::{num, vecn};

/// A URDF (or its `.arm.toml`) that cannot be used as an arm. `Display` is one line:
/// `<file>: <reason>`.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "{}: {}",
    escape_controls(&path.display().to_string()),
    escape_controls(&one_line(&reason.to_string()))
)]
pub struct RobotError {
    /// The URDF file (or `<string>`), or its `.arm.toml`.
    pub path: PathBuf,
    /// What is wrong, naming the element.
    pub reason: Fault,
}

impl RobotError {
    fn new(path: &Path, reason: Fault) -> Self {
        RobotError {
            path: path.to_path_buf(),
            reason,
        }
    }
}

/// `collision "name"`, or `collision 2` for the second unnamed one.
fn element_label(element: &str, name: Option<&str>, index: usize) -> String {
    match name {
        Some(n) => format!("{element} \"{n}\""),
        None => format!("{element} {}", index + 1),
    }
}

/// Folds a message onto one line.
fn one_line(s: &str) -> String {
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

/// What is wrong with a URDF, the reason of a [`RobotError`]: a fault, possibly inside the
/// element it is about ([`Fault::Link`], [`Fault::Joint`], [`Fault::Element`],
/// [`Fault::Inertial`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Fault {
    /// The file cannot be read.
    #[error("cannot read: {0}")]
    Read(String),
    /// urdf-rs cannot read the XML.
    #[error("malformed URDF: {0}")]
    Malformed(String),
    /// The `.arm.toml` beside the URDF is wrong.
    #[error(transparent)]
    Config(#[from] super::config::ConfigError),
    /// The end-effector link asked for does not exist.
    #[error(transparent)]
    Arm(#[from] super::ArmError),
    /// A fault of one link.
    #[error("link \"{link}\": {fault}")]
    Link {
        /// The link's name.
        link: String,
        /// What is wrong with it.
        fault: Box<Fault>,
    },
    /// A fault of one joint.
    #[error("joint \"{joint}\": {fault}")]
    Joint {
        /// The joint's name.
        joint: String,
        /// What is wrong with it.
        fault: Box<Fault>,
    },
    /// A fault of one collision or visual element of a link.
    #[error("{}: {fault}", element_label(element, name.as_deref(), *index))]
    Element {
        /// `collision` or `visual`.
        element: &'static str,
        /// Its name (quoted in the message), when the file gives one.
        name: Option<String>,
        /// Its index among the link's elements of that kind (0-based; the message counts
        /// from 1 when there is no name).
        index: usize,
        /// What is wrong with it.
        fault: Box<Fault>,
    },
    /// A fault of a link's `<inertial>`.
    #[error("inertial: {0}")]
    Inertial(Box<Fault>),
    /// A number the world files' bounds refuse (not finite, or beyond 1e9), or a vector of
    /// the wrong length: the message of `crate::world::build::num` and `vecn`.
    #[error("{0}")]
    Number(String),
    /// A link without a name (numbered from 1).
    #[error("link {number}: empty name")]
    EmptyLinkName {
        /// The link's position in the file, from 1.
        number: usize,
    },
    /// A second link or joint of the same name.
    #[error("defined twice")]
    DefinedTwice,
    /// A floating, planar or spherical joint.
    #[error(
        "type {kind} is not supported for arms (only revolute, continuous, prismatic and fixed \
         joints on a fixed base)"
    )]
    UnsupportedJoint {
        /// `floating`, `planar` or `spherical`.
        kind: &'static str,
    },
    /// A joint's parent link is not defined.
    #[error("parent link \"{link}\" is not defined")]
    UndefinedParent {
        /// The parent's name.
        link: String,
    },
    /// A joint's child link is not defined.
    #[error("child link \"{link}\" is not defined")]
    UndefinedChild {
        /// The child's name.
        link: String,
    },
    /// A joint whose parent and child are the same link.
    #[error("link \"{link}\" is its own parent")]
    OwnParent {
        /// The link.
        link: String,
    },
    /// A link that is the child of two joints.
    #[error("child of two joints, \"{first}\" and \"{second}\" (a cycle or a closed chain)")]
    TwoParents {
        /// The first joint.
        first: String,
        /// The second joint.
        second: String,
    },
    /// Every link has a parent.
    #[error("the joints form a cycle: every link has a parent")]
    NoRoot,
    /// More than one link is no joint's child.
    #[error(
        "{count} roots (links that are no joint's child): {}{}; an arm is one tree",
        first.join(", "),
        if *count > first.len() { ", ..." } else { "" }
    )]
    Roots {
        /// How many roots.
        count: usize,
        /// The first few of them.
        first: Vec<String>,
    },
    /// A link the root does not reach: the joints form a cycle through it.
    #[error("the joints form a cycle through it")]
    Cycle,
    /// No joint moves.
    #[error(
        "no movable joint (revolute, continuous or prismatic, not a mimic): an arm needs at \
         least one to control"
    )]
    NoMovableJoint,
    /// A joint axis that is zero or not finite.
    #[error("axis {0:?} must be finite and non-zero")]
    Axis([f64; 3]),
    /// A mimic's multiplier or offset is not finite.
    #[error("mimic multiplier and offset must be finite")]
    MimicNotFinite,
    /// A mimic of a joint the file does not define.
    #[error("mimics joint \"{joint}\", which is not defined")]
    MimicUndefined {
        /// The joint mimicked.
        joint: String,
    },
    /// A mimic of a fixed joint.
    #[error("mimics joint \"{joint}\", which does not move")]
    MimicFixed {
        /// The joint mimicked.
        joint: String,
    },
    /// Mimics that mimic each other in a circle.
    #[error("mimic chain through \"{leader}\" is a cycle")]
    MimicCycle {
        /// The first joint mimicked.
        leader: String,
    },
    /// A limit bound is NaN.
    #[error("limit is NaN")]
    LimitNan,
    /// `lower > upper`.
    #[error("limit lower {lower} > upper {upper}")]
    LimitOrder {
        /// The lower bound.
        lower: f64,
        /// The upper bound.
        upper: f64,
    },
    /// A finite limit bound beyond the world files' bound (`crate::world::build::num`'s
    /// message).
    #[error("{0}; omit the bound for an unbounded joint")]
    LimitBound(String),
    /// A mass or inertia entry that is not finite.
    #[error("mass and inertia must be finite")]
    InertialNotFinite,
    /// An inertia entry beyond the world files' bound (`crate::world::build::num`'s message).
    #[error("inertia {0}")]
    InertiaEntry(String),
    /// A mass that is not positive (with a nonzero inertia).
    #[error("mass {0} must be > 0")]
    Mass(f64),
    /// An inertia with a negative principal moment.
    #[error("inertia has a negative principal moment ({0:.3e})")]
    NegativeMoment(f64),
    /// Principal moments that no rigid body has.
    #[error("principal moments violate the triangle inequality")]
    Triangle,
    /// A size that is negative or not finite.
    #[error("{what} {value} must be finite and >= 0")]
    Size {
        /// `box size`, `radius` or `length`.
        what: &'static str,
        /// The value given.
        value: f64,
    },
    /// A mesh in a URDF received over the bus (no file is read for it).
    #[error(
        "mesh \"{filename}\": no file is read for a URDF loaded over the bus (primitives only: \
         box, cylinder, capsule, sphere)"
    )]
    MeshOverBus {
        /// The mesh reference.
        filename: String,
    },
    /// A mesh reference that resolves to no file ([`resolve`]).
    #[error(
        "mesh \"{filename}\" not found (use --package-path NAME=DIR or ROS_PACKAGE_PATH; first \
         place tried: {})",
        tried.as_ref().map(|p| p.display().to_string()).unwrap_or_default()
    )]
    MeshNotFound {
        /// The mesh reference.
        filename: String,
        /// The first place looked in.
        tried: Option<PathBuf>,
    },
}

impl Fault {
    fn link(link: &str, fault: Fault) -> Fault {
        Fault::Link {
            link: link.to_string(),
            fault: Box::new(fault),
        }
    }
    fn joint(joint: &str, fault: Fault) -> Fault {
        Fault::Joint {
            joint: joint.to_string(),
            fault: Box::new(fault),
        }
    }
    fn inertial(fault: Fault) -> Fault {
        Fault::Inertial(Box::new(fault))
    }
}

/// How to load a URDF.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// `package://NAME/…` → `DIR/…`, tried first.
    pub package_paths: Vec<(String, PathBuf)>,
    /// The end-effector link; default: [`super::Arm::default_ee`].
    pub ee: Option<String>,
    /// Do not consult `ROS_PACKAGE_PATH` (for reproducible tests).
    pub ignore_ros_package_path: bool,
    /// Read no file on the URDF's behalf: a mesh is refused (primitives only). For URDF text
    /// received from a client over the bus.
    pub no_files: bool,
}

/// Load a URDF file.
pub fn load(path: &Path, opts: &LoadOptions) -> Result<Arm, RobotError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| RobotError::new(path, Fault::Read(e.to_string())))?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse(&text, path, &dir, opts)
}

/// Parse URDF text. `path` names it in errors; `dir` is where relative mesh paths start.
pub fn parse(text: &str, path: &Path, dir: &Path, opts: &LoadOptions) -> Result<Arm, RobotError> {
    let err = |r: Fault| RobotError::new(path, r);
    let robot =
        urdf_rs::read_from_string(text).map_err(|e| err(Fault::Malformed(e.to_string())))?;
    let mut notes = Vec::new();

    // Links by name.
    let mut by_name: HashMap<&str, usize> = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if l.name.is_empty() {
            return Err(err(Fault::EmptyLinkName { number: i + 1 }));
        }
        if by_name.insert(&l.name, i).is_some() {
            return Err(err(Fault::link(&l.name, Fault::DefinedTwice)));
        }
    }
    let mut names: Vec<String> = robot.links.iter().map(|l| l.name.clone()).collect();
    // Drake's implicit `world` link.
    let world_parent = robot
        .joints
        .iter()
        .any(|j| j.parent.link == "world" && !by_name.contains_key("world"));
    let world_idx = names.len();
    if world_parent {
        names.push("world".into());
        notes.push("parent link \"world\" is not defined: taken as the fixed base".into());
    }
    let link_of = |name: &str| -> Option<usize> {
        by_name
            .get(name)
            .copied()
            .or((world_parent && name == "world").then_some(world_idx))
    };

    // Joints: check names, kinds and links.
    let mut joint_names: HashMap<&str, usize> = HashMap::new();
    let mut parent_joint: Vec<Option<usize>> = vec![None; names.len()];
    for (ji, j) in robot.joints.iter().enumerate() {
        let jn = &j.name;
        let jerr = |f: Fault| err(Fault::joint(jn, f));
        if joint_names.insert(jn, ji).is_some() {
            return Err(jerr(Fault::DefinedTwice));
        }
        use urdf_rs::JointType as T;
        if matches!(j.joint_type, T::Floating | T::Planar | T::Spherical) {
            let kind = match j.joint_type {
                T::Floating => "floating",
                T::Planar => "planar",
                _ => "spherical",
            };
            return Err(jerr(Fault::UnsupportedJoint { kind }));
        }
        let p = link_of(&j.parent.link).ok_or_else(|| {
            jerr(Fault::UndefinedParent {
                link: j.parent.link.clone(),
            })
        })?;
        let c = link_of(&j.child.link).ok_or_else(|| {
            jerr(Fault::UndefinedChild {
                link: j.child.link.clone(),
            })
        })?;
        if p == c {
            return Err(jerr(Fault::OwnParent {
                link: j.child.link.clone(),
            }));
        }
        if let Some(other) = parent_joint[c] {
            return Err(err(Fault::link(
                &names[c],
                Fault::TwoParents {
                    first: robot.joints[other].name.clone(),
                    second: jn.clone(),
                },
            )));
        }
        parent_joint[c] = Some(ji);
    }

    // Exactly one root, and every link reachable from it.
    let roots: Vec<usize> = (0..names.len())
        .filter(|&i| parent_joint[i].is_none())
        .collect();
    match roots.len() {
        0 => return Err(err(Fault::NoRoot)),
        1 => {}
        _ => {
            return Err(err(Fault::Roots {
                count: roots.len(),
                first: roots.iter().take(4).map(|&i| names[i].clone()).collect(),
            }));
        }
    }
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); names.len()];
    for j in &robot.joints {
        children[link_of(&j.parent.link).unwrap_or(0)].push(link_of(&j.child.link).unwrap_or(0));
    }
    // Depth-first order, children in URDF joint order.
    let mut order = Vec::with_capacity(names.len());
    let mut stack = vec![roots[0]];
    while let Some(i) = stack.pop() {
        order.push(i);
        for &c in children[i].iter().rev() {
            stack.push(c);
        }
    }
    if order.len() != names.len() {
        let lost = (0..names.len()).find(|i| !order.contains(i)).unwrap_or(0);
        return Err(err(Fault::link(&names[lost], Fault::Cycle)));
    }
    let mut new_index = vec![0; names.len()];
    for (k, &i) in order.iter().enumerate() {
        new_index[i] = k;
    }

    // Degrees of freedom in URDF joint order (movable, non-mimic).
    let movable = |t: &urdf_rs::JointType| {
        matches!(
            t,
            urdf_rs::JointType::Revolute
                | urdf_rs::JointType::Continuous
                | urdf_rs::JointType::Prismatic
        )
    };
    let mut dof_of_joint: HashMap<&str, usize> = HashMap::new();
    let mut dofs = Vec::new();
    for j in &robot.joints {
        if movable(&j.joint_type) && j.mimic.is_none() {
            let kind = kind_of(&j.joint_type);
            let (lower, upper) =
                limits(j, kind, &mut notes).map_err(|r| err(Fault::joint(&j.name, r)))?;
            dof_of_joint.insert(&j.name, dofs.len());
            dofs.push(Dof {
                name: j.name.clone(),
                kind,
                lower,
                upper,
                link: new_index[link_of(&j.child.link).unwrap_or(0)],
            });
        }
    }

    if dofs.is_empty() {
        return Err(err(Fault::NoMovableJoint));
    }

    // Links in the new order.
    let mut links = Vec::with_capacity(names.len());
    let mut visuals_skipped = 0;
    for &i in &order {
        let name = names[i].clone();
        let urdf_link = robot.links.get(i);
        let ctx = |r: Fault| err(Fault::link(&name, r));
        let inertial = match urdf_link {
            Some(l) => inertial(&l.inertial).map_err(ctx)?,
            None => None,
        };
        let collision = match urdf_link {
            Some(l) => collision(l, path, dir, opts, &mut notes).map_err(ctx)?,
            None => Vec::new(),
        };
        let visual = match urdf_link {
            Some(l) => visuals(l, path, dir, opts, &mut visuals_skipped),
            None => Vec::new(),
        };
        let (parent, joint, kind, parent_from_joint, axis, drive) = match parent_joint[i] {
            None => (
                None,
                String::new(),
                JointKind::Fixed,
                Isometry3::identity(),
                Vector3::z_axis(),
                Drive::Fixed,
            ),
            Some(ji) => {
                let j = &robot.joints[ji];
                let jctx = |r: Fault| err(Fault::joint(&j.name, r));
                let origin = pose(&j.origin).map_err(jctx)?;
                let kind = kind_of(&j.joint_type);
                let a = Vector3::from(j.axis.xyz.0);
                let axis = if kind == JointKind::Fixed {
                    Vector3::z_axis()
                } else {
                    if !a.iter().all(|v| v.is_finite()) || a.norm() < 1e-12 {
                        return Err(jctx(Fault::Axis(j.axis.xyz.0)));
                    }
                    Unit::new_normalize(a)
                };
                let drive = if kind == JointKind::Fixed {
                    Drive::Fixed
                } else if let Some(m) = &j.mimic {
                    let lead = resolve_mimic(&robot, &m.joint, &dof_of_joint).map_err(jctx)?;
                    let (multiplier, offset) =
                        (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
                    if !(multiplier.is_finite() && offset.is_finite()) {
                        return Err(jctx(Fault::MimicNotFinite));
                    }
                    let number = |what: &str, v: f64| num(what, v).map_err(Fault::Number);
                    number("mimic multiplier", multiplier).map_err(jctx)?;
                    number("mimic offset", offset).map_err(jctx)?;
                    // A mimic of a mimic composes; so does the bound.
                    let (dof, m0, o0) = lead;
                    let (multiplier, offset) = (multiplier * m0, multiplier * o0 + offset);
                    number("composed mimic multiplier", multiplier).map_err(jctx)?;
                    number("composed mimic offset", offset).map_err(jctx)?;
                    Drive::Mimic {
                        dof,
                        multiplier,
                        offset,
                    }
                } else {
                    Drive::Dof(dof_of_joint[j.name.as_str()])
                };
                (
                    Some(new_index[parent_of(&robot, ji, &link_of)]),
                    j.name.clone(),
                    kind,
                    origin,
                    axis,
                    drive,
                )
            }
        };
        links.push(Link {
            name,
            parent,
            joint,
            kind,
            parent_from_joint,
            axis,
            drive,
            inertial,
            collision,
            visual,
        });
    }

    if visuals_skipped > 0 {
        notes.push(format!(
            "{visuals_skipped} visual element(s) are drawn with the collision geometry instead (only primitives and STL/OBJ meshes that resolve are drawn)"
        ));
    }
    let mut arm = Arm {
        name: robot.name.clone(),
        links,
        dofs,
        ee: 0,
        notes,
    };
    match &opts.ee {
        Some(e) => arm.set_ee(e).map_err(|e| err(e.into()))?,
        None => {
            arm.ee = arm.default_ee();
            let leaves = arm.leaves();
            if leaves.len() > 1 {
                let others: Vec<&str> = leaves
                    .iter()
                    .filter(|&&i| i != arm.ee)
                    .take(6)
                    .map(|&i| arm.links[i].name.as_str())
                    .collect();
                arm.notes.push(format!(
                    "end effector \"{}\": the end of the longest chain of movable joints among {} leaf links (others: {}{}); --ee LINK picks another",
                    arm.links[arm.ee].name,
                    leaves.len(),
                    others.join(", "),
                    if leaves.len() > 7 { ", ..." } else { "" }
                ));
            }
        }
    }
    Ok(arm)
}

fn parent_of(robot: &urdf_rs::Robot, ji: usize, link_of: &dyn Fn(&str) -> Option<usize>) -> usize {
    link_of(&robot.joints[ji].parent.link).unwrap_or(0)
}

fn kind_of(t: &urdf_rs::JointType) -> JointKind {
    match t {
        urdf_rs::JointType::Revolute => JointKind::Revolute,
        urdf_rs::JointType::Continuous => JointKind::Continuous,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        _ => JointKind::Fixed,
    }
}

/// Follow mimic chains to a degree of freedom: `(dof, multiplier, offset)`.
fn resolve_mimic(
    robot: &urdf_rs::Robot,
    leader: &str,
    dofs: &HashMap<&str, usize>,
) -> Result<(usize, f64, f64), Fault> {
    let (mut name, mut mult, mut off) = (leader.to_string(), 1.0, 0.0);
    for _ in 0..=robot.joints.len() {
        if let Some(&d) = dofs.get(name.as_str()) {
            return Ok((d, mult, off));
        }
        let j = robot
            .joints
            .iter()
            .find(|j| j.name == name)
            .ok_or_else(|| Fault::MimicUndefined {
                joint: name.clone(),
            })?;
        match &j.mimic {
            Some(m) => {
                let (a, b) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
                // θ_name = a θ_lead + b, and we hold θ = mult θ_name + off.
                off += mult * b;
                mult *= a;
                name = m.joint.clone();
            }
            None => return Err(Fault::MimicFixed { joint: name }),
        }
    }
    Err(Fault::MimicCycle {
        leader: leader.to_string(),
    })
}

fn limits(
    j: &urdf_rs::Joint,
    kind: JointKind,
    notes: &mut Vec<String>,
) -> Result<(f64, f64), Fault> {
    if kind == JointKind::Continuous {
        return Ok((f64::NEG_INFINITY, f64::INFINITY));
    }
    let (lo, hi) = (j.limit.lower, j.limit.upper);
    if lo.is_nan() || hi.is_nan() {
        return Err(Fault::LimitNan);
    }
    if lo > hi {
        return Err(Fault::LimitOrder {
            lower: lo,
            upper: hi,
        });
    }
    // An omitted bound is infinite (unbounded); a finite one must be of a usable size.
    for (v, what) in [(lo, "limit lower"), (hi, "limit upper")] {
        if v.is_finite() {
            num(what, v).map_err(Fault::LimitBound)?;
        }
    }
    if lo == hi {
        notes.push(format!(
            "joint \"{}\": limit lower = upper = {lo}: taken as unbounded",
            j.name
        ));
        return Ok((f64::NEG_INFINITY, f64::INFINITY));
    }
    Ok((lo, hi))
}

/// A pose whose numbers are finite and of magnitude at most the world files' bound
/// ([`crate::world::build::MAX_MAGNITUDE`], through [`vecn`]).
fn pose(p: &urdf_rs::Pose) -> Result<Isometry3<f64>, Fault> {
    vecn::<3>("origin xyz", &p.xyz.0).map_err(Fault::Number)?;
    vecn::<3>("origin rpy", &p.rpy.0).map_err(Fault::Number)?;
    let [r, pi, y] = p.rpy.0;
    Ok(Isometry3::from_parts(
        Translation3::from(Vector3::from(p.xyz.0)),
        UnitQuaternion::from_euler_angles(r, pi, y),
    ))
}

fn inertial(i: &urdf_rs::Inertial) -> Result<Option<Inertial>, Fault> {
    let m = i.mass.value;
    let t = &i.inertia;
    let vals = [t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz];
    if !m.is_finite() || vals.iter().any(|v| !v.is_finite()) {
        return Err(Fault::inertial(Fault::InertialNotFinite));
    }
    num("mass", m).map_err(|e| Fault::inertial(Fault::Number(e)))?;
    for (v, name) in vals.iter().zip(["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]) {
        num(name, *v).map_err(|e| Fault::inertial(Fault::InertiaEntry(e)))?;
    }
    if m == 0.0 && vals.iter().all(|&v| v == 0.0) {
        return Ok(None);
    }
    if m <= 0.0 {
        return Err(Fault::inertial(Fault::Mass(m)));
    }
    let inertia = Matrix3::new(
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    );
    let origin = pose(&i.origin).map_err(Fault::inertial)?;
    // Rotate the inertia from the inertial frame into link axes.
    let r = origin.rotation.to_rotation_matrix();
    let inertia = r.matrix() * inertia * r.matrix().transpose();
    let eig = inertia.symmetric_eigenvalues();
    let scale = eig.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    let tol = 1e-9 * scale.max(1e-300);
    if eig.iter().any(|&e| e < -tol) {
        return Err(Fault::inertial(Fault::NegativeMoment(eig.min())));
    }
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    if a + b < c - tol || a + c < b - tol || b + c < a - tol {
        return Err(Fault::inertial(Fault::Triangle));
    }
    Ok(Some(Inertial {
        mass: m,
        com: origin.translation.vector,
        inertia,
    }))
}

fn collision(
    l: &urdf_rs::Link,
    path: &Path,
    dir: &Path,
    opts: &LoadOptions,
    notes: &mut Vec<String>,
) -> Result<Vec<CollisionGeom>, Fault> {
    let items = l
        .collision
        .iter()
        .map(|c| (c.name.as_ref(), &c.origin, &c.geometry));
    geometries(&l.name, "collision", items, path, dir, opts, notes)
}

/// The visual geometry of a link, for pictures: what can be drawn (primitives, STL and OBJ
/// meshes that resolve); the rest (COLLADA, glTF, missing files) is counted in
/// `skipped_total` (one note per arm). Never an error: a URDF whose visuals cannot be drawn
/// still loads.
fn visuals(
    l: &urdf_rs::Link,
    path: &Path,
    dir: &Path,
    opts: &LoadOptions,
    skipped_total: &mut usize,
) -> Vec<CollisionGeom> {
    let mut out = Vec::new();
    let mut skipped = 0;
    for v in &l.visual {
        if let urdf_rs::Geometry::Mesh { filename, .. } = &v.geometry {
            let lower = filename.to_ascii_lowercase();
            if !(lower.ends_with(".stl") || lower.ends_with(".obj")) || opts.no_files {
                skipped += 1;
                continue;
            }
        }
        let items = std::iter::once((v.name.as_ref(), &v.origin, &v.geometry));
        let mut ignored = Vec::new();
        match geometries(&l.name, "visual", items, path, dir, opts, &mut ignored) {
            Ok(g) => out.extend(g),
            Err(_) => skipped += 1,
        }
    }
    *skipped_total += skipped;
    out
}

fn geometries<'g>(
    link: &str,
    what: &'static str,
    items: impl Iterator<Item = (Option<&'g String>, &'g urdf_rs::Pose, &'g urdf_rs::Geometry)>,
    path: &Path,
    dir: &Path,
    opts: &LoadOptions,
    notes: &mut Vec<String>,
) -> Result<Vec<CollisionGeom>, Fault> {
    let mut out = Vec::new();
    for (k, (name, origin, geometry)) in items.enumerate() {
        let label = match name {
            Some(n) => format!("{what} \"{n}\""),
            None => format!("{what} {}", k + 1),
        };
        let ctx = |r: Fault| Fault::Element {
            element: what,
            name: name.cloned(),
            index: k,
            fault: Box::new(r),
        };
        let link_from_geom = pose(origin).map_err(ctx)?;
        let pos = |v: f64, what: &'static str| -> Result<f64, Fault> {
            if !v.is_finite() || v < 0.0 {
                Err(ctx(Fault::Size { what, value: v }))
            } else {
                num(what, v).map_err(|e| ctx(Fault::Number(e)))
            }
        };
        let geometry = match geometry {
            urdf_rs::Geometry::Box { size } => {
                let s = size.0;
                for v in s {
                    pos(v, "box size")?;
                }
                if s.contains(&0.0) {
                    notes.push(format!("link \"{link}\": {label}: zero-size box skipped"));
                    continue;
                }
                Geometry::Cuboid {
                    half_extents: Vector3::from(s) * 0.5,
                }
            }
            urdf_rs::Geometry::Cylinder { radius, length } => {
                let (r, h) = (pos(*radius, "radius")?, pos(*length, "length")?);
                if r == 0.0 || h == 0.0 {
                    notes.push(format!(
                        "link \"{link}\": {label}: degenerate cylinder skipped"
                    ));
                    continue;
                }
                Geometry::Cylinder {
                    radius: r,
                    length: h,
                }
            }
            urdf_rs::Geometry::Capsule { radius, length } => {
                let (r, h) = (pos(*radius, "radius")?, pos(*length, "length")?);
                if r == 0.0 {
                    notes.push(format!(
                        "link \"{link}\": {label}: capsule of radius 0 skipped"
                    ));
                    continue;
                }
                Geometry::Capsule {
                    radius: r,
                    length: h,
                }
            }
            urdf_rs::Geometry::Sphere { radius } => {
                let r = pos(*radius, "radius")?;
                if r == 0.0 {
                    notes.push(format!(
                        "link \"{link}\": {label}: sphere of radius 0 skipped"
                    ));
                    continue;
                }
                Geometry::Sphere { radius: r }
            }
            urdf_rs::Geometry::Mesh { filename, scale } => {
                if opts.no_files {
                    return Err(ctx(Fault::MeshOverBus {
                        filename: filename.clone(),
                    }));
                }
                let scale = scale.map(|s| s.0).unwrap_or([1.0; 3]);
                vecn::<3>("mesh scale", &scale).map_err(|e| ctx(Fault::Number(e)))?;
                let p = resolve(filename, path, dir, opts).map_err(ctx)?;
                Geometry::Mesh {
                    path: p,
                    scale: Vector3::from(scale),
                }
            }
        };
        out.push(CollisionGeom {
            link_from_geom,
            geometry,
        });
    }
    Ok(out)
}

/// Resolve a mesh reference to an existing file. See the module documentation.
pub fn resolve(
    filename: &str,
    urdf: &Path,
    dir: &Path,
    opts: &LoadOptions,
) -> Result<PathBuf, Fault> {
    let mut tried: Vec<PathBuf> = Vec::new();
    if let Some(rest) = filename.strip_prefix("package://") {
        let (pkg, rel) = rest.split_once('/').unwrap_or((rest, ""));
        for (n, d) in &opts.package_paths {
            if n == pkg {
                tried.push(d.join(rel));
            }
        }
        if let Some(rpp) =
            std::env::var_os("ROS_PACKAGE_PATH").filter(|_| !opts.ignore_ros_package_path)
        {
            {
                for e in std::env::split_paths(&rpp) {
                    if e.file_name().is_some_and(|b| b == pkg) {
                        tried.push(e.join(rel));
                    }
                    tried.push(e.join(pkg).join(rel));
                }
            }
        }
        let start = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        let abs = std::fs::canonicalize(start).unwrap_or_else(|_| start.to_path_buf());
        for a in abs.ancestors() {
            if a.file_name().is_some_and(|b| b == pkg) {
                tried.push(a.join(rel));
            }
            tried.push(a.join(pkg).join(rel));
        }
    } else if let Some(abs) = filename.strip_prefix("file://") {
        tried.push(PathBuf::from(abs));
    } else {
        let p = Path::new(filename);
        tried.push(if p.is_absolute() {
            p.to_path_buf()
        } else {
            dir.join(p)
        });
    }
    if let Some(found) = tried.iter().find(|p| p.is_file()) {
        return Ok(found.clone());
    }
    let _ = urdf;
    Err(Fault::MeshNotFound {
        filename: filename.to_string(),
        tried: tried.into_iter().next(),
    })
}
