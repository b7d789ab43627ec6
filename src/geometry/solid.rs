//! The true shapes of both dimensions as one [`Shape<D>`]: balls, capsules, ellipses and
//! ellipsoids, and faceted shapes (boxes, polygons, convex hulls, meshes), with every
//! [`TrueShape`] and [`Solid`] query written once.
//!
//! parry2d and parry3d are separate crates with types of their own, so what goes through
//! parry (distances, ray casts, convex distances) and the parametrisation of the curved
//! boundaries sit behind [`Space`], implemented for `Dim<2>` in [`super::shape2d`] and for
//! `Dim<3>` in [`super::shape3d`], beside the constructors of each dimension.

use std::fmt::Debug;

use super::la;
use super::quadric::Ellipsoid;
use super::shapes::{Patch, Plane, Solid};
use super::{Surface, TrueShape};

/// The dimension `D` as a type, for [`Space`].
#[derive(Clone, Copy, Debug)]
pub struct Dim<const D: usize>;

/// What a dimension supplies to [`Shape`]: its parry shapes and queries, and the
/// parametrised pieces of its curved boundaries (see [`Patch::Param`]).
pub trait Space<const D: usize>: 'static {
    /// parry's side of a shape: a convex parry shape and its pose, or the dimension's
    /// non-convex boundary (a closed polyline, a closed triangle mesh).
    type Parry: Clone + Debug + Send + Sync;
    /// The parry side of a ball.
    fn ball(center: &[f64; D], radius: f64) -> Self::Parry;
    /// Signed Euclidean distance from `q` (finite) to the boundary, negative inside.
    fn signed_distance(p: &Self::Parry, q: &[f64; D]) -> f64;
    /// [`Solid::ray_boundary`].
    fn ray_boundary(p: &Self::Parry, origin: &[f64; D], dir: &[f64; D], max_t: f64) -> Option<f64>;
    /// The distance between two convex parry shapes (0 when they intersect); `None` when
    /// either is not one.
    fn distance(a: &Self::Parry, b: &Self::Parry) -> Option<f64>;
    /// Patches covering a curved boundary.
    fn round_patches(r: &Round<D>) -> Vec<Patch<D>>;
    /// [`Solid::param_point`] of a curved boundary.
    fn round_point(r: &Round<D>, map: u8, s: [f64; 2]) -> [f64; D];
    /// [`Solid::param_lipschitz`] of a curved boundary.
    fn round_lipschitz(r: &Round<D>, map: u8) -> [f64; 2];
    /// [`TrueShape::surface`] (pictures of 3-D shapes; `None` by default).
    fn surface(_shape: &Shape<D>) -> Option<Surface>
    where
        Dim<D>: Space<D>,
    {
        None
    }
}

/// A true shape in the world frame. Build one with the constructors of its dimension
/// ([`super::shape2d::Solid2`], [`super::shape3d::Solid3`]), which validate their input
/// and explain what is wrong in a one-line `Err`.
#[derive(Clone, Debug)]
pub struct Shape<const D: usize>
where
    Dim<D>: Space<D>,
{
    pub(super) kind: Kind<D>,
    /// parry's side; `None` only for ellipses and ellipsoids (closed forms instead).
    pub(super) parry: Option<<Dim<D> as Space<D>>::Parry>,
}

#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // one per shape, never in bulk
pub(super) enum Kind<const D: usize> {
    Round(Round<D>),
    Faceted(Faceted<D>),
}

/// A shape with a curved boundary (all convex).
#[derive(Clone, Debug)]
pub enum Round<const D: usize> {
    /// A ball.
    Ball {
        /// Centre.
        center: [f64; D],
        /// Radius.
        radius: f64,
    },
    /// The points within `radius` of the segment `±half_height` along the local y axis
    /// (the second column of `rot`).
    Capsule {
        /// Centre.
        center: [f64; D],
        /// Rotation (rows).
        rot: [[f64; D]; D],
        /// Half the segment's length.
        half_height: f64,
        /// Radius.
        radius: f64,
    },
    /// An ellipse or ellipsoid.
    Ellipsoid(Ellipsoid<D>),
}

/// A shape whose boundary is flat pieces: edges in 2-D, triangles in 3-D.
#[derive(Clone, Debug)]
pub(super) struct Faceted<const D: usize> {
    /// The flat pieces, outward oriented (counter-clockwise edges; outward triangles).
    pub facets: Vec<[[f64; D]; D]>,
    /// The supporting plane of each face.
    pub planes: Vec<Plane<D>>,
    pub vertices: Vec<[f64; D]>,
    /// Points along the creases (edges between non-coplanar faces of a surface), where the
    /// radial function has ridges: the fit samples them with the vertices. Empty in 2-D.
    pub creases: Vec<[f64; D]>,
    pub centroid: [f64; D],
    pub convex: bool,
}

/// `v > 0`, or the error naming `name`.
pub(super) fn positive(name: &str, v: f64) -> Result<(), String> {
    if v > 0.0 {
        Ok(())
    } else {
        Err(format!("{name} must be > 0 (got {v})"))
    }
}

/// The axis-aligned box of `pts`, each padded by `pad`.
pub(super) fn bounds<const D: usize>(pts: &[[f64; D]], pad: f64) -> ([f64; D], [f64; D]) {
    let mut lo = [f64::INFINITY; D];
    let mut hi = [f64::NEG_INFINITY; D];
    for p in pts {
        for k in 0..D {
            lo[k] = lo[k].min(p[k] - pad);
            hi[k] = hi[k].max(p[k] + pad);
        }
    }
    (lo, hi)
}

impl<const D: usize> Shape<D>
where
    Dim<D>: Space<D>,
{
    /// A ball (a disk in 2-D), `radius > 0`.
    pub fn ball(center: [f64; D], radius: f64) -> Result<Self, String> {
        positive("radius", radius)?;
        Ok(Shape {
            kind: Kind::Round(Round::Ball { center, radius }),
            parry: Some(Dim::<D>::ball(&center, radius)),
        })
    }

    /// An ellipse or ellipsoid with semi-axes (> 0) along the columns of `rot`.
    pub fn ellipsoid(
        center: [f64; D],
        semi_axes: [f64; D],
        rot: [[f64; D]; D],
    ) -> Result<Self, String> {
        for (k, e) in semi_axes.iter().enumerate() {
            positive(&format!("semi_axes[{k}]"), *e)?;
        }
        Ok(Shape {
            kind: Kind::Round(Round::Ellipsoid(Ellipsoid {
                center,
                rot,
                semi_axes,
            })),
            parry: None,
        })
    }

    /// A capsule after checking its sizes; `parry` makes parry's side of it.
    pub(super) fn capsule_with(
        center: [f64; D],
        half_height: f64,
        radius: f64,
        rot: [[f64; D]; D],
        parry: impl FnOnce() -> <Dim<D> as Space<D>>::Parry,
    ) -> Result<Self, String> {
        positive("radius", radius)?;
        if half_height < 0.0 {
            return Err(format!("half_height must be >= 0 (got {half_height})"));
        }
        Ok(Shape {
            kind: Kind::Round(Round::Capsule {
                center,
                rot,
                half_height,
                radius,
            }),
            parry: Some(parry()),
        })
    }

    /// The centre and matrix `A` of `β = (q − c)ᵀA(q − c) − 1` for an ellipse or
    /// ellipsoid, `None` for other shapes.
    pub fn quadric(&self) -> Option<([f64; D], [[f64; D]; D])> {
        match &self.kind {
            Kind::Round(Round::Ellipsoid(e)) => Some((e.center, e.matrix())),
            _ => None,
        }
    }
}

impl<const D: usize> TrueShape<D> for Shape<D>
where
    Dim<D>: Space<D>,
{
    fn signed_distance(&self, q: &[f64; D]) -> f64 {
        if !q.iter().all(|v| v.is_finite()) {
            return f64::NAN;
        }
        match (&self.kind, &self.parry) {
            (Kind::Round(Round::Ellipsoid(e)), _) => e.signed_distance(q),
            (_, Some(p)) => Dim::<D>::signed_distance(p, q),
            (_, None) => f64::NAN, // unreachable: the other kinds carry a parry shape
        }
    }

    fn surface(&self) -> Option<Surface> {
        Dim::<D>::surface(self)
    }
}

impl<const D: usize> Solid<D> for Shape<D>
where
    Dim<D>: Space<D>,
{
    fn ray_boundary(&self, origin: &[f64; D], dir: &[f64; D], max_t: f64) -> Option<f64> {
        match (&self.kind, &self.parry) {
            (Kind::Round(Round::Ellipsoid(e)), _) => {
                e.ray_params(origin, dir).into_iter().find(|&t| t <= max_t)
            }
            (_, Some(p)) => Dim::<D>::ray_boundary(p, origin, dir, max_t),
            (_, None) => None,
        }
    }

    fn aabb(&self) -> ([f64; D], [f64; D]) {
        match &self.kind {
            Kind::Round(Round::Ball { center, radius }) => bounds(&[*center], *radius),
            Kind::Round(Round::Capsule {
                center,
                rot,
                half_height,
                radius,
            }) => {
                let local: [f64; D] =
                    std::array::from_fn(|i| if i == 1 { *half_height } else { 0.0 });
                let a = la::add(center, &la::mat_vec(rot, &local));
                let b = la::sub(center, &la::mat_vec(rot, &local));
                bounds(&[a, b], *radius)
            }
            Kind::Round(Round::Ellipsoid(e)) => e.aabb(),
            Kind::Faceted(f) => bounds(&f.vertices, 0.0),
        }
    }

    fn is_convex(&self) -> bool {
        match &self.kind {
            Kind::Faceted(f) => f.convex,
            Kind::Round(_) => true,
        }
    }

    fn centroid(&self) -> [f64; D] {
        match &self.kind {
            Kind::Round(Round::Ball { center, .. } | Round::Capsule { center, .. }) => *center,
            Kind::Round(Round::Ellipsoid(e)) => e.center,
            Kind::Faceted(f) => f.centroid,
        }
    }

    fn face_planes(&self) -> Option<Vec<Plane<D>>> {
        match &self.kind {
            Kind::Faceted(f) => Some(f.planes.clone()),
            Kind::Round(_) => None,
        }
    }

    fn corners(&self) -> Vec<[f64; D]> {
        match &self.kind {
            Kind::Faceted(f) => f.vertices.iter().chain(&f.creases).copied().collect(),
            Kind::Round(_) => vec![],
        }
    }

    fn boundary_patches(&self) -> Vec<Patch<D>> {
        match &self.kind {
            Kind::Faceted(f) => f.facets.iter().map(|t| Patch::Flat(*t)).collect(),
            Kind::Round(r) => Dim::<D>::round_patches(r),
        }
    }

    fn param_point(&self, map: u8, s: [f64; 2]) -> [f64; D] {
        match &self.kind {
            Kind::Round(r) => Dim::<D>::round_point(r, map, s),
            Kind::Faceted(_) => [f64::NAN; D],
        }
    }

    fn param_lipschitz(&self, map: u8) -> [f64; 2] {
        match &self.kind {
            Kind::Round(r) => Dim::<D>::round_lipschitz(r, map),
            Kind::Faceted(_) => [0.0, 0.0],
        }
    }

    fn exact_distance(&self, other: &Self) -> Option<f64> {
        Dim::<D>::distance(self.parry.as_ref()?, other.parry.as_ref()?)
    }
}
