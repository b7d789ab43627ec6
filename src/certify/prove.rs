//! The proved certificate: a computer-assisted proof, by interval arithmetic and branch and
//! bound, that a sphere world's function is a navigation function (`docs/theory.md`, "The
//! proved certificate").
//!
//! The census ([`crate::nav::census`]) samples: it finds the critical points its Newton starts
//! converge to. The proof covers the workspace's bounding box with boxes and closes every box
//! by one of five interval tests, each a theorem about *every* point of the box
//! ([`crate::interval`] encloses `β_i`, `γ`, `∇L` and `∇²L` over it, rounded outwards):
//!
//! 1. **outside**: some `β_i < 0` on the whole box (it lies in an obstacle or outside the
//!    workspace);
//! 2. **radial**: `2k − Σ_j (q − q_d)·∇β_j/β_j > 0`, i.e. `φ̂ = γ^k/β` strictly increases along
//!    rays from the destination: no critical point but `q_d` itself (this closes the boxes
//!    around the destination);
//! 3. **collar**: the box meets one boundary `β_i = 0` and
//!    `β_i (k ∇γ·∇β_i/γ − Σ_{j≠i} ∇β_j·∇β_i/β_j) − ‖∇β_i‖² < 0` on it, i.e.
//!    `∇L·∇β_i < 0` at every free point: no critical point in the box, and `φ` rises towards
//!    the boundary;
//! 4. **gradient**: a component of `∇L = k∇γ/γ − Σ ∇β_j/β_j` keeps its sign on the box;
//! 5. **Krawczyk**: with `c` the box's midpoint and `Y ≈ (∇²L(c))⁻¹`, the Krawczyk image
//!    `K = c − Y∇L(c) + (I − Y∇²L(X))(X − c)` misses the box (no zero of `∇L` in it) or lies in
//!    its interior (exactly one zero, in `K`). A proved zero's Morse index is read from the
//!    signs of the enclosed Hessian's determinant, trace and principal minors, which must be
//!    certain.
//!
//! A box no test closes is bisected (at a slightly off-centre point, so a critical point on a
//! symmetry plane is not cut in two for ever); one narrower than [`ProofOptions::min_width`]
//! times the workspace radius, or left when the box or time budget runs out, is reported
//! *open*. The function is proved a navigation function ([`Proof::proved`]) when no box is
//! open, the only minimum is the destination (a non-degenerate minimum of `φ` whenever
//! `β(q_d) > 0`, which is checked), and every other critical point is a non-degenerate saddle
//! (index between 1 and `D − 1`): that, with `φ = 1` on the boundary by construction, is the
//! definition. The Morse sum is reported beside `χ(F)` as a cross-check the proof does not
//! need.

use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::geometry::Implicit;
use crate::interval::Interval;
use crate::nav::census::euler_characteristic;
use crate::nav::{Nav, PurgingMap, SphereWorld, Switches};
use crate::scalar::{Jet1, Jet2};

/// How far the proof may go.
#[derive(Clone, Debug)]
pub struct ProofOptions {
    /// A box narrower than this fraction of the workspace radius is not split again: it is
    /// reported open.
    pub min_width: f64,
    /// Stop after this many boxes (the unprocessed ones are reported open).
    pub max_boxes: usize,
    /// Stop after this many seconds (the unprocessed ones are reported open).
    pub time_limit_s: f64,
    /// Stop as soon as a level of the bisection has proved a critical point of a forbidden
    /// index (a minimum besides the destination, or a maximum): the function is refuted and
    /// the rest is reported open. The tuner's search over `k` needs no more.
    pub stop_at_refutation: bool,
}

impl Default for ProofOptions {
    fn default() -> Self {
        ProofOptions {
            min_width: 1e-10,
            max_boxes: 200_000_000,
            time_limit_s: 600.0,
            stop_at_refutation: false,
        }
    }
}

/// How many boxes each test closed.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ClosedBy {
    /// Outside free space.
    pub outside: usize,
    /// `φ̂` increasing along rays from the destination.
    pub radial: usize,
    /// The collar lemma at one boundary.
    pub collar: usize,
    /// A gradient component of fixed sign.
    pub gradient: usize,
    /// Krawczyk: no zero of `∇L`.
    pub krawczyk_empty: usize,
    /// Krawczyk: exactly one zero, of proved index.
    pub krawczyk_unique: usize,
}

/// A critical point the proof located: it lies in the box `[lo, hi]`, is the only critical
/// point there, and has the proved Morse index.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProvedPoint {
    /// Lower corner of the enclosure.
    pub lo: Vec<f64>,
    /// Upper corner of the enclosure.
    pub hi: Vec<f64>,
    /// Morse index (number of negative Hessian eigenvalues), proved.
    pub index: usize,
    /// Whether this is the destination.
    pub destination: bool,
}

/// A box the proof could not close, and why.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OpenBox {
    /// Lower corner.
    pub lo: Vec<f64>,
    /// Upper corner.
    pub hi: Vec<f64>,
    /// Why it is open.
    pub reason: String,
}

/// The outcome of a proof attempt, with its statistics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Proof {
    /// What was proved about: `"sphere_world"`, or `"model_sphere_world"` for a star world
    /// (the model world's function is proved; the star-to-sphere map `h` is checked on
    /// samples only, see [`Proof::unproved`]).
    pub subject: String,
    /// What the proof does not cover, one line each (empty for a sphere world).
    pub unproved: Vec<String>,
    /// 2 or 3.
    pub dim: usize,
    /// Every critical point in free space, destination first, each proved unique in its
    /// enclosure with its index (complete when no box is open).
    pub critical_points: Vec<ProvedPoint>,
    /// Boxes closed, by test.
    pub closed_by: ClosedBy,
    /// Boxes examined.
    pub boxes: usize,
    /// The deepest bisection level reached.
    pub max_depth: usize,
    /// Boxes left open (at most [`MAX_OPEN_LISTED`] listed; `open_count` counts all).
    pub open: Vec<OpenBox>,
    /// How many boxes are open.
    pub open_count: usize,
    /// `χ(F)`.
    pub euler_characteristic: i64,
    /// `Σ (−1)^index` over the proved critical points.
    pub morse_sum: i64,
    /// Wall time, s.
    pub elapsed_s: f64,
    /// Boxes examined per second of wall time.
    pub boxes_per_s: f64,
    /// Whether `β(q_d) > 0` was proved.
    pub destination_free: bool,
    /// Star worlds with compact switches: the proof that the star-to-sphere map is a
    /// diffeomorphism (`null` otherwise).
    #[serde(default)]
    pub map: Option<MapProof>,
    /// What the proof could not establish, one line each (empty when proved).
    pub violations: Vec<String>,
}

/// How many open boxes a [`Proof`] lists.
pub const MAX_OPEN_LISTED: usize = 20;

impl Proof {
    /// Whether the proof is complete and shows a navigation function (see the module docs):
    /// every box closed, no critical point but saddles besides the destination, and nothing
    /// left to samples.
    pub fn proved(&self) -> bool {
        self.violations.is_empty() && self.unproved.is_empty()
    }

    /// Whether the proof shows the function is *not* a navigation function: a critical point
    /// of a forbidden index exists (proved to exist, with its index), or the destination is
    /// not in free space. Open boxes alone refute nothing.
    pub fn refuted(&self) -> bool {
        self.critical_points
            .iter()
            .any(|p| (!p.destination && p.index == 0) || p.index == self.dim)
            || !self.destination_free
    }

    /// Critical points by proved index `0..=dim`.
    pub fn counts(&self) -> Vec<usize> {
        let mut c = vec![0; self.dim + 1];
        for p in &self.critical_points {
            c[p.index.min(self.dim)] += 1;
        }
        c
    }
}

type Bx<const D: usize> = [Interval; D];

enum Outcome<const D: usize> {
    Closed(Test),
    Point(Bx<D>, usize),
    Split,
}

#[derive(Clone, Copy)]
enum Test {
    Outside,
    Radial,
    Collar,
    Gradient,
    KrawczykEmpty,
}

/// Where a box is bisected: just off its middle (see the module docs).
const SPLIT: f64 = 0.4921875 + 1.0 / 3000.0;

fn dot<const D: usize>(a: &[Interval; D], b: &[Interval; D]) -> Interval {
    let mut s = a[0] * b[0];
    for i in 1..D {
        s = s + a[i] * b[i];
    }
    s
}

/// The Morse index of every symmetric matrix in the interval matrix `h`, if the enclosure
/// decides it (D = 2 or 3; see the module docs).
pub fn certain_index<const D: usize>(h: &[[Interval; D]; D]) -> Option<usize> {
    match D {
        2 => {
            let det = h[0][0] * h[1][1] - h[0][1].sqr();
            let tr = h[0][0] + h[1][1];
            if det.hi < 0.0 {
                Some(1)
            } else if det.lo > 0.0 && tr.lo > 0.0 {
                Some(0)
            } else if det.lo > 0.0 && tr.hi < 0.0 {
                Some(2)
            } else {
                None
            }
        }
        3 => {
            // The characteristic polynomial λ³ − c2 λ² + c1 λ − c0 of a symmetric matrix.
            let (a, b, c) = (h[0][0], h[1][1], h[2][2]);
            let (x, y, z) = (h[0][1], h[0][2], h[1][2]);
            let c2 = a + b + c;
            let c1 = a * b - x.sqr() + a * c - y.sqr() + b * c - z.sqr();
            let c0 = a * (b * c - z.sqr()) - x * (x * c - z * y) + y * (x * z - b * y);
            if c0.lo > 0.0 {
                // Zero or two negative eigenvalues: zero exactly when c2 > 0 and c1 > 0.
                if c2.lo > 0.0 && c1.lo > 0.0 {
                    Some(0)
                } else if c2.hi < 0.0 || c1.hi < 0.0 {
                    Some(2)
                } else {
                    None
                }
            } else if c0.hi < 0.0 {
                // One or three: three exactly when −H is positive definite.
                if c2.hi < 0.0 && c1.lo > 0.0 {
                    Some(3)
                } else if c2.lo > 0.0 || c1.hi < 0.0 {
                    Some(1)
                } else {
                    None
                }
            } else {
                None
            }
        }
        _ => None,
    }
}

/// The inverse of a plain `D × D` matrix (Gauss–Jordan with partial pivoting), `None` when it
/// is singular or not finite.
fn inverse<const D: usize>(a: [[f64; D]; D]) -> Option<[[f64; D]; D]> {
    let mut cols = [[0.0; D]; D];
    for (j, col) in cols.iter_mut().enumerate() {
        let mut e = [0.0; D];
        e[j] = 1.0;
        *col = crate::linalg::solve(a, e)?;
    }
    let inv: [[f64; D]; D] = std::array::from_fn(|i| std::array::from_fn(|j| cols[j][i]));
    inv.iter().flatten().all(|v| v.is_finite()).then_some(inv)
}

/// Try to close one box of a sphere world's bounding box (see the module docs).
fn examine<const D: usize>(w: &SphereWorld<D>, x: &Bx<D>) -> Outcome<D> {
    let q = Jet1::<D, Interval>::seeded_point(x);
    let n = w.len();
    let betas: Vec<Jet1<D, Interval>> = (0..=n).map(|i| w.beta(i, &q)).collect();
    if betas.iter().any(|b| b.re.hi <= 0.0) {
        return Outcome::Closed(Test::Outside);
    }
    let gamma = w.gamma(&q);
    let touching: Vec<usize> = (0..=n).filter(|&i| betas[i].re.lo <= 0.0).collect();
    let dq: [Interval; D] = std::array::from_fn(|i| x[i] - w.destination[i]);
    match touching.as_slice() {
        [] => {
            let mut r = Interval::point(2.0 * w.k);
            for b in &betas {
                r = r - dot(&dq, &b.grad) / b.re;
            }
            if r.lo > 0.0 {
                return Outcome::Closed(Test::Radial);
            }
            if !(gamma.re.lo > 0.0) {
                return Outcome::Split;
            }
            let l1 = w.census_eval(&q);
            if l1.grad.iter().any(|g| !g.contains(0.0)) {
                return Outcome::Closed(Test::Gradient);
            }
            krawczyk(w, x)
        }
        [i] => {
            let i = *i;
            if !(gamma.re.lo > 0.0) {
                return Outcome::Split;
            }
            let bi = &betas[i];
            let mut a = dot(&gamma.grad, &bi.grad) * w.k / gamma.re;
            for (j, bj) in betas.iter().enumerate() {
                if j != i {
                    a = a - dot(&bj.grad, &bi.grad) / bj.re;
                }
            }
            let b_plus = Interval::new(bi.re.lo.max(0.0), bi.re.hi);
            let p = b_plus * a - dot(&bi.grad, &bi.grad);
            if p.hi < 0.0 {
                Outcome::Closed(Test::Collar)
            } else {
                Outcome::Split
            }
        }
        _ => Outcome::Split,
    }
}

/// The Krawczyk test on a box where every `β_i > 0` and `γ > 0`.
fn krawczyk<const D: usize>(w: &SphereWorld<D>, x: &Bx<D>) -> Outcome<D> {
    let c: [f64; D] = std::array::from_fn(|i| x[i].mid());
    let at_c = Jet1::<D, Interval>::seeded_point(&c.map(Interval::point));
    let fc = w.census_eval(&at_c).grad;
    let jx = w.census_eval(&Jet2::<D, Interval>::seeded_point(x)).hess;
    let mid: [[f64; D]; D] = std::array::from_fn(|i| std::array::from_fn(|j| jx[i][j].mid()));
    let Some(y) = inverse(mid) else {
        return Outcome::Split;
    };
    let mut k = [Interval::ZERO; D];
    for i in 0..D {
        let mut yf = Interval::ZERO;
        for j in 0..D {
            yf = yf + fc[j] * y[i][j];
        }
        let mut acc = Interval::point(c[i]) - yf;
        for m in 0..D {
            let mut e = Interval::point(if i == m { 1.0 } else { 0.0 });
            for j in 0..D {
                e = e - jx[j][m] * y[i][j];
            }
            acc = acc + e * (x[m] - c[m]);
        }
        k[i] = acc;
    }
    if (0..D).any(|i| k[i].intersect(x[i]).is_none()) {
        return Outcome::Closed(Test::KrawczykEmpty);
    }
    if (0..D).all(|i| x[i].interior_contains(k[i])) {
        // One zero, in K ⊂ X: its index from the Hessian over K (tighter than over X).
        let hk = w.census_eval(&Jet2::<D, Interval>::seeded_point(&k)).hess;
        if let Some(index) = certain_index(&hk) {
            return Outcome::Point(k, index);
        }
    }
    Outcome::Split
}

fn bisect<const D: usize>(x: &Bx<D>) -> [Bx<D>; 2] {
    let (dim, _) = (0..D)
        .map(|i| (i, x[i].hi - x[i].lo))
        .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
    let s = x[dim].lo + (x[dim].hi - x[dim].lo) * SPLIT;
    let mut a = *x;
    let mut b = *x;
    a[dim].hi = s;
    b[dim].lo = s;
    [a, b]
}

/// The box `c ± r` for every radius in `r`, its ends rounded outwards: it holds the closed
/// ball `B̄(c, r)` of the exact reals (a box built as `c − r`, `c + r` rounded to nearest may
/// miss a sliver of it).
pub fn ball_box<const D: usize>(c: &[f64; D], r: Interval) -> [Interval; D] {
    let r = Interval::new(-r.hi, r.hi);
    std::array::from_fn(|i| Interval::point(c[i]) + r)
}

/// The [`crate::interval::libm_self_test`]'s failures as proof violations: a proof on a
/// machine whose libm misses the bound the enclosures assume refuses itself.
fn libm_violations() -> Vec<String> {
    crate::interval::libm_self_test()
        .iter()
        .map(|f| format!("the libm self-test failed, so no enclosure is trusted: {f}"))
        .collect()
}

fn corners<const D: usize>(x: &Bx<D>) -> (Vec<f64>, Vec<f64>) {
    (
        x.iter().map(|v| v.lo).collect(),
        x.iter().map(|v| v.hi).collect(),
    )
}

/// Prove (or fail to prove) that a sphere world's function is a navigation function. The
/// proof covers both forms (they share `φ̂`'s critical points). `progress` is called after
/// each bisection level with the boxes examined so far and the level's size.
pub fn prove_sphere_world<const D: usize>(
    w: &SphereWorld<D>,
    opts: &ProofOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Proof {
    let t0 = Instant::now();
    let r0 = w.workspace_radius;
    let tiny = opts.min_width * r0;
    let root = ball_box(&w.workspace_center, Interval::point(r0));
    let mut frontier = vec![root];
    let mut closed = ClosedBy::default();
    let mut points = Vec::new();
    let mut open: Vec<OpenBox> = Vec::new();
    let mut open_count = 0usize;
    let mut boxes = 0usize;
    let mut depth = 0usize;
    let mut stopped: Option<String> = None;
    while !frontier.is_empty() {
        if boxes >= opts.max_boxes {
            stopped = Some(format!("the box budget ({}) ran out", opts.max_boxes));
        } else if t0.elapsed().as_secs_f64() > opts.time_limit_s {
            stopped = Some(format!("the time limit ({} s) ran out", opts.time_limit_s));
        } else if opts.stop_at_refutation
            && points
                .iter()
                .any(|p: &ProvedPoint| p.index == 0 || p.index == D)
        {
            stopped = Some("stopped at the first proved minimum or maximum (refuted)".into());
        }
        if let Some(why) = &stopped {
            open_count += frontier.len();
            for x in frontier
                .iter()
                .take(MAX_OPEN_LISTED.saturating_sub(open.len()))
            {
                let (lo, hi) = corners(x);
                open.push(OpenBox {
                    lo,
                    hi,
                    reason: why.clone(),
                });
            }
            break;
        }
        boxes += frontier.len();
        let outcomes: Vec<Outcome<D>> = frontier.par_iter().map(|x| examine(w, x)).collect();
        let mut next = Vec::new();
        for (x, o) in frontier.iter().zip(outcomes) {
            match o {
                Outcome::Closed(t) => match t {
                    Test::Outside => closed.outside += 1,
                    Test::Radial => closed.radial += 1,
                    Test::Collar => closed.collar += 1,
                    Test::Gradient => closed.gradient += 1,
                    Test::KrawczykEmpty => closed.krawczyk_empty += 1,
                },
                Outcome::Point(k, index) => {
                    closed.krawczyk_unique += 1;
                    let (lo, hi) = corners(&k);
                    points.push(ProvedPoint {
                        lo,
                        hi,
                        index,
                        destination: false,
                    });
                }
                Outcome::Split => {
                    if x.iter().all(|v| v.hi - v.lo < tiny) {
                        open_count += 1;
                        if open.len() < MAX_OPEN_LISTED {
                            let (lo, hi) = corners(x);
                            open.push(OpenBox {
                                lo,
                                hi,
                                reason: format!(
                                    "no test closes it at width {:.1e} (min_width {:.0e} of the \
                                     workspace radius)",
                                    x[0].hi - x[0].lo,
                                    opts.min_width
                                ),
                            });
                        }
                    } else {
                        next.extend(bisect(x));
                    }
                }
            }
        }
        depth += 1;
        progress(boxes, next.len());
        frontier = next;
    }
    // The destination: a non-degenerate minimum of φ when β(q_d) > 0 (docs/theory.md).
    let qd = w.destination.map(Interval::point);
    let dest_free = (0..=w.len()).all(|i| w.beta(i, &qd).lo > 0.0);
    let (lo, hi) = corners(&qd);
    points.sort_by(|a, b| a.lo.partial_cmp(&b.lo).unwrap_or(std::cmp::Ordering::Equal));
    points.insert(
        0,
        ProvedPoint {
            lo,
            hi,
            index: 0,
            destination: true,
        },
    );
    let morse_sum = points
        .iter()
        .map(|p| if p.index % 2 == 0 { 1 } else { -1 })
        .sum();
    let mut violations = libm_violations();
    if !dest_free {
        violations.push("the destination is not provably in free space".to_string());
    }
    let extra_minima = points
        .iter()
        .filter(|p| !p.destination && p.index == 0)
        .count();
    if extra_minima > 0 {
        violations.push(format!(
            "{extra_minima} minimum(s) besides the destination, the first in [{}]",
            fmt_box(points.iter().find(|p| !p.destination && p.index == 0))
        ));
    }
    let maxima = points.iter().filter(|p| p.index == D).count();
    if maxima > 0 {
        violations.push(format!(
            "{maxima} interior maximum(s), the first in [{}]",
            fmt_box(points.iter().find(|p| p.index == D))
        ));
    }
    if open_count > 0 {
        violations.push(format!(
            "{open_count} box(es) left open, the first [{}]: {}",
            open.first()
                .map(|b| fmt_corners(&b.lo, &b.hi))
                .unwrap_or_default(),
            open.first().map(|b| b.reason.as_str()).unwrap_or("")
        ));
    }
    let elapsed_s = t0.elapsed().as_secs_f64();
    Proof {
        subject: "sphere_world".into(),
        unproved: Vec::new(),
        dim: D,
        critical_points: points,
        closed_by: closed,
        boxes,
        max_depth: depth,
        open,
        open_count,
        euler_characteristic: euler_characteristic(D, w.len()),
        morse_sum,
        elapsed_s,
        boxes_per_s: boxes as f64 / elapsed_s.max(1e-9),
        destination_free: dest_free,
        map: None,
        violations,
    }
}

/// Prove a navigation function: a sphere world's directly; for a star world, its model
/// sphere world's and, for compact switches without leaf purges, the star-to-sphere map's
/// ([`prove_map`]); what stays checked on samples is named in [`Proof::unproved`], and the
/// certificate stays `sampled`.
pub fn prove<const D: usize>(
    nav: &Nav<D>,
    opts: &ProofOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Proof {
    match nav {
        Nav::Sphere(w) => prove_sphere_world(w, opts, progress),
        Nav::Star(s) => prove_map(prove_sphere_world(&s.model, opts, progress), &s.map, opts),
    }
}

/// A star world's proof from its model sphere world's (`model`, as
/// [`prove_sphere_world`] gives it for the same `k`) and its map `h`: the compact map's
/// proof ([`prove_compact_map`]) where the switches are compact and there are no leaf
/// purges, else `h` named in [`Proof::unproved`].
pub fn prove_map<const D: usize>(mut p: Proof, map: &PurgingMap<D>, opts: &ProofOptions) -> Proof {
    p.subject = "model_sphere_world".into();
    match &map.switches {
        Switches::Compact { eps } if map.leaves.is_empty() => {
            let m = prove_compact_map(map, eps, opts);
            match m.violations.first() {
                None => p.subject = "star_world".into(),
                Some(v) => p.unproved.push(format!("the star-to-sphere map h: {v}")),
            }
            p.map = Some(m);
        }
        Switches::Compact { .. } => p.unproved.push(
            "the star-to-sphere map h: the leaf purges of compound obstacles are \
             checked on samples only"
                .into(),
        ),
        Switches::Analytic { .. } => p.unproved.push(format!(
            "the star-to-sphere map h: transform {} is checked on samples only (the \
             proof covers transform = \"compact\")",
            map.switches.transform().name()
        )),
    }
    p
}

/// The proof that a compact star-to-sphere map is a diffeomorphism of the closed free space
/// onto the model's (`docs/theory.md`, "The proved certificate"): along every direction of
/// every switched boundary the ray map is increasing with a proved slope and reaches the
/// model sphere, the sets `{β_j ≤ ε_j}` (each obstacle with its collar, the workspace's
/// outside with its collar) are pairwise disjoint, and the destination lies in none.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapProof {
    /// Per boundary (workspace first): the proved lower bound of the ray map's slope
    /// `∂g/∂t` over its collar (`null` for a boundary without a switch).
    pub slope_bounds: Vec<Option<f64>>,
    /// A lower bound of `det Dh` over the closed free space, from the proved bounds
    /// (`m^{D−1} ∂g/∂t` with both factors proved, rounded down).
    pub det_bound: f64,
    /// Direction boxes examined (every switched boundary).
    pub direction_boxes: usize,
    /// Boxes of the collar-disjointness check.
    pub collar_boxes: usize,
    /// Wall time, s.
    pub elapsed_s: f64,
    /// Of which the direction proofs (R), s.
    #[serde(default)]
    pub direction_s: f64,
    /// Of which the collar-disjointness check (D), s.
    #[serde(default)]
    pub collar_s: f64,
    /// What could not be proved, one line each (empty when proved).
    pub violations: Vec<String>,
}

/// Along every direction of boundary `j`: the ray map's slope bound and `r̂`'s range, or why
/// not (see [`MapProof`]). Directions are covered by boxes of `[−1, 1]^D` that meet the unit
/// sphere, bisected until each is decided.
fn ray_bound<const D: usize>(
    imp: &Implicit<D>,
    rho: f64,
    eps: f64,
    workspace: bool,
    opts: &ProofOptions,
    t0: Instant,
) -> Result<(f64, f64, Interval, usize), super::CertifyError> {
    let mut frontier = vec![[Interval::new(-1.0, 1.0); D]];
    let mut boxes = 0usize;
    let mut slope = f64::INFINITY;
    let mut m_min = f64::INFINITY;
    let mut range: Option<Interval> = None;
    let e = Interval::point(eps);
    // `None`: the box misses the unit sphere; `Some((r, Some((b, m))))`: decided, with its
    // slope bound b and m's lower bound; `Some((r, None))`: to split.
    let classify = |u: &Bx<D>| -> Option<(Interval, Option<(f64, f64)>)> {
        let n2 = crate::scalar::vec::norm2(u);
        if n2.hi < 1.0 || n2.lo > 1.0 {
            return None;
        }
        let r = imp.radius_enclosure(u);
        let ratio = Interval::point(rho) / r;
        let decided = if !(r.lo > 0.0 && r.hi.is_finite()) {
            None
        } else if workspace {
            // a = 1 − ρ₀/r̂ should be ≤ 0; where it is not, m ≥ ρ₀/r̂ and the last term of
            // ∂g/∂t is ≥ −4a/ε₀ (s₀² ≤ 1, |ζ′| ≤ 2).
            let m = ratio.lo.min(1.0);
            let a = (Interval::ONE - ratio).hi.max(0.0);
            let b = Interval::point(m) - Interval::point(4.0 * a) / e;
            let onto = Interval::point(rho) - (Interval::ONE - e).sqrt() * r;
            (b.lo > 0.0 && onto.lo > 0.0).then_some((b.lo, m))
        } else {
            // a = 1 − ρ/r̂ should be ≥ 0; where it is not, m ≥ 1 and the last term is
            // ≥ −4|a|(1 + ε)/ε (s² < 1 + ε).
            let m = ratio.lo.min(1.0);
            let a = (ratio - 1.0).hi.max(0.0);
            let b = Interval::point(m) - Interval::point(4.0 * a) * (e + 1.0) / e;
            let onto = (e + 1.0).sqrt() * r - rho;
            (b.lo > 0.0 && onto.lo > 0.0).then_some((b.lo, m))
        };
        Some((r, decided))
    };
    // Level by level, each level's boxes in parallel.
    while !frontier.is_empty() {
        boxes += frontier.len();
        if boxes > opts.max_boxes {
            return Err(super::CertifyError::BoxBudget(opts.max_boxes));
        }
        if t0.elapsed().as_secs_f64() > opts.time_limit_s {
            return Err(super::CertifyError::TimeLimit(opts.time_limit_s));
        }
        let outcomes: Vec<_> = frontier.par_iter().map(classify).collect();
        let mut next = Vec::new();
        for (u, o) in frontier.iter().zip(outcomes) {
            match o {
                None => {}
                Some((r, Some((b, m)))) => {
                    slope = crate::linalg::nan_min(slope, b);
                    m_min = crate::linalg::nan_min(m_min, m);
                    range = Some(range.map_or(r, |x| x.hull(r)));
                }
                Some((r, None)) => {
                    if u.iter().all(|v| v.hi - v.lo < 1e-9) {
                        return Err(super::CertifyError::NoSlope {
                            direction: u.iter().map(|v| v.mid()).collect(),
                            lo: r.lo,
                            hi: r.hi,
                            rho,
                            eps,
                        });
                    }
                    next.extend(bisect(u));
                }
            }
        }
        frontier = next;
    }
    Ok((slope, m_min, range.unwrap_or(Interval::ENTIRE), boxes))
}

/// Prove a compact star-to-sphere map a diffeomorphism (see [`MapProof`]).
pub fn prove_compact_map<const D: usize>(
    map: &PurgingMap<D>,
    eps: &[f64],
    opts: &ProofOptions,
) -> MapProof {
    let t0 = Instant::now();
    let m = map.boundaries();
    let mut out = MapProof {
        slope_bounds: vec![None; m],
        det_bound: 1.0,
        direction_boxes: 0,
        collar_boxes: 0,
        elapsed_s: 0.0,
        direction_s: 0.0,
        collar_s: 0.0,
        violations: libm_violations(),
    };
    let name = |j: usize| {
        if j == 0 {
            "the workspace".to_string()
        } else {
            format!("obstacle {}", j - 1)
        }
    };
    // r̂'s proved range per boundary, for the disjointness check's quick exclusions.
    let mut ranges = vec![Interval::ENTIRE; m];
    for j in 0..m {
        let (imp, rho) = map.boundary(j);
        if let Implicit::Ball { radius, .. } = imp {
            ranges[j] = Interval::point(*radius);
        }
        if map.is_fixed(j) {
            continue;
        }
        let e = eps.get(j).copied().unwrap_or(0.0);
        if !(e > 0.0 && (j > 0 || e < 1.0)) {
            out.violations.push(format!(
                "{}: collar width {e} (a switched boundary needs 0 < ε{})",
                name(j),
                if j == 0 { " < 1" } else { "" }
            ));
            continue;
        }
        match ray_bound(imp, rho, e, j == 0, opts, t0) {
            Ok((b, mm, r, n)) => {
                // det Dh = m^{D−1} ∂g/∂t on the collar: a lower bound, rounded down.
                out.slope_bounds[j] = Some(b);
                let det = Interval::point(mm).powf(D as f64 - 1.0) * b;
                out.det_bound = crate::linalg::nan_min(out.det_bound, det.lo);
                out.direction_boxes += n;
                ranges[j] = r;
            }
            Err(v) => out.violations.push(format!("{}: {v}", name(j))),
        }
    }
    out.direction_s = t0.elapsed().as_secs_f64();
    if !out.violations.is_empty() {
        out.elapsed_s = t0.elapsed().as_secs_f64();
        return out;
    }
    let width = |j: usize| if map.is_fixed(j) { 0.0 } else { eps[j] };
    // The destination lies in no closed collar (nor obstacle).
    let qd = map.destination.map(Interval::point);
    for j in 0..m {
        let b = map_beta(map, j, &qd);
        if !(b.lo > width(j)) {
            out.violations.push(format!(
                "the destination is not provably outside the closed collar of {} (β = [{:.3e}, \
                 {:.3e}], ε = {})",
                name(j),
                b.lo,
                b.hi,
                width(j)
            ));
        }
    }
    // The sets {β_j ≤ ε_j} are pairwise disjoint: no box meets two of them. The root box holds
    // the ball of radius max r̂₀ (rounded up) about c₀, so every point outside it (or on its
    // boundary) has β₀ ≤ 0 ≤ ε₀; an obstacle's set is star-shaped about its centre, so if the
    // centre is in the root box and the set reached outside, it would cross the root box's
    // boundary inside a box that meets both it and the workspace's set.
    let c0 = map.boundary(0).0.center();
    let big = Interval::point(ranges[0].hi) * 1.0001;
    let root = ball_box(&c0, big);
    let tiny = 1e-9 * big.hi;
    for j in 1..m {
        let c = map.boundary(j).0.center();
        if !(0..D).all(|i| root[i].contains(c[i])) {
            out.violations.push(format!(
                "the centre of {} lies outside the workspace's bounding box",
                name(j)
            ));
        }
    }
    if !out.violations.is_empty() {
        out.elapsed_s = t0.elapsed().as_secs_f64();
        return out;
    }
    let mut frontier = vec![root];
    // The boundaries whose set {β_j ≤ ε_j} the box may meet.
    let near = |x: &Bx<D>| -> Vec<usize> {
        let mut near = Vec::new();
        for j in 0..m {
            let c = map.boundary(j).0.center();
            let t2 =
                crate::scalar::vec::norm2(&std::array::from_fn::<Interval, D, _>(|i| x[i] - c[i]));
            let w = width(j);
            // Quick exclusions from r̂'s range: β_j = t²/r̂² − 1 (obstacle), 1 − t²/r̂²
            // (workspace), enclosed with interval operations.
            let s2 = t2 / ranges[j].sqr();
            let beta = if j == 0 { Interval::ONE - s2 } else { s2 - 1.0 };
            let clear = beta.lo > w;
            if !clear && map_beta(map, j, x).lo <= w {
                near.push(j);
            }
        }
        near
    };
    'levels: while !frontier.is_empty() {
        out.collar_boxes += frontier.len();
        if out.collar_boxes > opts.max_boxes {
            out.violations.push(format!(
                "the collar check's box budget ({}) ran out",
                opts.max_boxes
            ));
            break;
        }
        if t0.elapsed().as_secs_f64() > opts.time_limit_s {
            out.violations.push(format!(
                "the collar check ran out of time ({} s)",
                opts.time_limit_s
            ));
            break;
        }
        let outcomes: Vec<Vec<usize>> = frontier.par_iter().map(near).collect();
        let mut next = Vec::new();
        for (x, n) in frontier.iter().zip(outcomes) {
            if n.len() <= 1 {
                continue;
            }
            if x.iter().all(|v| v.hi - v.lo < tiny) {
                out.violations.push(format!(
                    "the collars of {} and {} are not provably disjoint near [{}]",
                    name(n[0]),
                    name(n[1]),
                    fmt_corners(&corners(x).0, &corners(x).1)
                ));
                break 'levels;
            }
            next.extend(bisect(x));
        }
        frontier = next;
    }
    out.elapsed_s = t0.elapsed().as_secs_f64();
    out.collar_s = out.elapsed_s - out.direction_s;
    out
}

/// `β_j` of the map enclosed over a box (`j = 0` the workspace, positive inside).
fn map_beta<const D: usize>(map: &PurgingMap<D>, j: usize, x: &Bx<D>) -> Interval {
    let b = map.boundary(j).0.beta_enclosure(x);
    if j == 0 { -b } else { b }
}

/// Whether a service proves the worlds it serves (by default; `natmo serve --sampled`,
/// `--require-proof`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ProofPolicy {
    /// No proof (`--sampled`): certificates are `sampled`.
    Off,
    /// Prove every world (and goal override) at load, within the tuning's budget: a proof
    /// that refutes the function keeps it out; an incomplete one leaves it `sampled` and
    /// served.
    #[default]
    Prove,
    /// Serve only functions whose certificate is `proved`.
    Require,
}

/// How a certificate was obtained (`certificate` in `natmo check --json` and on
/// `natmo/world/{w}`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Certificate {
    /// The sampled census (and for star worlds the sampled check of `h`).
    Sampled,
    /// A complete interval proof ([`Proof::proved`]).
    Proved,
}

fn fmt_corners(lo: &[f64], hi: &[f64]) -> String {
    lo.iter()
        .zip(hi)
        .map(|(a, b)| format!("{a:.6}..{b:.6}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn fmt_box(p: Option<&ProvedPoint>) -> String {
    p.map(|p| fmt_corners(&p.lo, &p.hi)).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nav::Form;
    use proptest::prelude::*;

    fn world3(k: f64) -> SphereWorld<3> {
        SphereWorld {
            destination: [3.0, 0.0, 1.0],
            workspace_center: [0.0, 0.0, 0.0],
            workspace_radius: 6.0,
            centers: vec![[0.5, 0.5, 0.0], [-2.0, -1.0, 2.0]],
            radii: vec![1.0, 0.7],
            k,
            form: Form::KoditschekRimon,
        }
    }

    fn sound<const D: usize>(
        w: &SphereWorld<D>,
        x: &[Interval; D],
        q: &[f64; D],
    ) -> Result<(), String> {
        for i in 0..=w.len() {
            let b = w.beta(i, &Jet1::<D, Interval>::seeded_point(x));
            let p = w.beta(i, &Jet1::<D>::point(q));
            if !b.re.contains(p.re) || (0..D).any(|j| !b.grad[j].contains(p.grad[j])) {
                return Err(format!("beta_{i}: {b:?} misses {p:?}"));
            }
        }
        let g = w.gamma(&Jet1::<D, Interval>::seeded_point(x));
        if !g.re.contains(w.gamma(q)) {
            return Err("gamma".into());
        }
        if (0..=w.len()).all(|i| w.beta(i, x).lo > 0.0) {
            let l = w.census_eval(&Jet2::<D, Interval>::seeded_point(x));
            let p = w.census_eval(&Jet2::<D>::point(q));
            for j in 0..D {
                if !l.grad[j].contains(p.grad[j]) {
                    return Err(format!("grad L {j}: {:?} misses {}", l.grad[j], p.grad[j]));
                }
                for m in 0..D {
                    if !l.hess[j][m].contains(p.hess[j][m]) {
                        return Err(format!(
                            "hess L {j}{m}: {:?} misses {}",
                            l.hess[j][m], p.hess[j][m]
                        ));
                    }
                }
            }
            if !l.re.contains(p.re) {
                return Err("L".into());
            }
            let phi = w.eval(x);
            if !phi.contains(w.eval(q)) {
                return Err(format!("phi: {phi:?} misses {}", w.eval(q)));
            }
        }
        Ok(())
    }

    fn shapes2() -> Vec<Implicit<2>> {
        vec![
            Implicit::Trig {
                center: [0.5, -0.2],
                cos: vec![2.0, 0.3, -0.2, 0.05, 0.02],
                sin: vec![0.0, -0.1, 0.15, -0.04, 0.01],
            },
            Implicit::Quadric {
                center: [0.1, 0.3],
                a: [[0.5, 0.1], [0.1, 0.8]],
            },
            Implicit::Superquadric {
                center: [-0.3, 0.2],
                axes: [[0.8, 0.6], [-0.6, 0.8]],
                semi: [1.5, 0.7],
                p: 6,
            },
            Implicit::Ball {
                center: [0.0, 1.0],
                radius: 0.7,
            },
        ]
    }

    proptest! {
        /// The shapes' interval evaluations (used by the proof of the star-to-sphere map)
        /// enclose their point values: `β` at a random point of a random box, and `r̂` along
        /// a random direction of a random direction box.
        #[test]
        fn shape_enclosures_hold_the_point_values(
            c in proptest::array::uniform2(-4.0f64..4.0),
            half in proptest::array::uniform2(1e-6f64..0.5),
            t in proptest::array::uniform2(0.0f64..=1.0),
            coeffs in proptest::collection::vec(-0.1f64..0.1, 9),
            v in proptest::array::uniform3(-1.0f64..1.0),
        ) {
            let x: [Interval; 2] = std::array::from_fn(|i| Interval::new(c[i] - half[i], c[i] + half[i]));
            let q: [f64; 2] = std::array::from_fn(|i| x[i].lo + (x[i].hi - x[i].lo) * t[i]);
            for s in shapes2() {
                let b = s.beta_enclosure(&x);
                prop_assert!(b.contains(s.beta(&q)), "{s:?}: {b:?} misses {}", s.beta(&q));
                let d: [f64; 2] = std::array::from_fn(|i| q[i] - s.center()[i]);
                let n = (d[0] * d[0] + d[1] * d[1]).sqrt();
                let dx: [Interval; 2] = std::array::from_fn(|i| x[i] - s.center()[i]);
                let r = s.radius_enclosure(&dx);
                let rv = s.radius(&[d[0] / n, d[1] / n]);
                prop_assert!(r.contains(rv), "{s:?}: r {r:?} misses {rv}");
            }
            // A fitted 3-D radial function of degree 2 along a direction box.
            let mut cs = vec![1.5];
            cs.extend(coeffs.iter().take(8));
            let radial = crate::geometry::implicit::RadialFn::<3>::new(2, cs);
            let s3 = Implicit::Radial { center: [0.0; 3], radial };
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-3);
            let u: [f64; 3] = std::array::from_fn(|i| v[i] / n);
            let ub: [Interval; 3] = std::array::from_fn(|i| Interval::new(u[i] - half[0], u[i] + half[1]));
            let r = s3.radius_enclosure(&ub);
            prop_assert!(r.contains(s3.radius(&u)), "radial: {r:?} misses {}", s3.radius(&u));
        }

        /// The interval jets enclose the point jets: at a random point of a random box, the
        /// plain value, gradient and Hessian of β_i, γ, L and φ lie in the box's enclosures.
        #[test]
        fn enclosures_hold_the_point_values(
            c in proptest::array::uniform3(-5.0f64..5.0),
            half in proptest::array::uniform3(1e-6f64..0.8),
            t in proptest::array::uniform3(0.0f64..=1.0),
            k in 2.0f64..40.0,
        ) {
            let w3 = world3(k);
            let x3: [Interval; 3] = std::array::from_fn(|i| Interval::new(c[i] - half[i], c[i] + half[i]));
            let q3: [f64; 3] = std::array::from_fn(|i| x3[i].lo + (x3[i].hi - x3[i].lo) * t[i]);
            prop_assert!(sound(&w3, &x3, &q3).is_ok(), "{:?}", sound(&w3, &x3, &q3));
            let w2 = two_disks(k);
            let x2 = [x3[0], x3[1]];
            let q2 = [q3[0], q3[1]];
            prop_assert!(sound(&w2, &x2, &q2).is_ok(), "{:?}", sound(&w2, &x2, &q2));
        }
    }

    proptest! {
        /// The root box `c ± r` holds the exact reals `c − r` and `c + r` (checked without
        /// rounding: the error-free sum gives the exact `c ∓ r` as `s + err`, and `lo − s` is
        /// exact for neighbouring numbers), at any magnitude; the old round-to-nearest box
        /// missed one of them about half the time.
        #[test]
        fn root_boxes_hold_the_exact_ball(
            c in proptest::array::uniform3(prop_oneof![-1e6f64..1e6, -1.0f64..1.0]),
            r in prop_oneof![1e-3f64..10.0, 1.0f64..1e7],
        ) {
            let two_sum = |a: f64, b: f64| {
                let s = a + b;
                let bb = s - a;
                (s, (a - (s - bb)) + (b - bb))
            };
            let b = ball_box(&c, Interval::point(r));
            for i in 0..3 {
                let (s, e) = two_sum(c[i], -r);
                prop_assert!(b[i].lo - s <= e, "{} − {r}: {:?}", c[i], b[i]);
                let (s, e) = two_sum(c[i], r);
                prop_assert!(b[i].hi - s >= e, "{} + {r}: {:?}", c[i], b[i]);
            }
        }
    }

    #[test]
    fn the_libm_self_test_passes_here_so_proofs_do_not_refuse_themselves() {
        assert!(libm_violations().is_empty(), "{:?}", libm_violations());
    }

    /// A 3-D world: the saddles behind the two balls have index 2 (read from the 3 × 3
    /// interval Hessian), and the Morse sum is χ = 1 + 2.
    #[test]
    fn a_three_d_world_is_proved_with_index_two_saddles() {
        for k in [2.0, 12.0] {
            let p = prove_sphere_world(&world3(k), &ProofOptions::default(), &|_, _| {});
            assert!(p.proved(), "k = {k}: {:?}", p.violations);
            assert_eq!(p.counts(), vec![1, 0, 2, 0]);
            assert_eq!(p.morse_sum, p.euler_characteristic);
        }
    }

    fn two_disks(k: f64) -> SphereWorld<2> {
        SphereWorld {
            destination: [0.0, 0.0],
            workspace_center: [0.0, 0.0],
            workspace_radius: 10.0,
            centers: vec![[4.0, 0.5], [-3.0, -4.0]],
            radii: vec![1.0, 1.5],
            k,
            form: Form::KoditschekRimon,
        }
    }

    #[test]
    fn a_two_disk_world_is_proved_with_one_saddle_per_disk() {
        let p = prove_sphere_world(&two_disks(4.0), &ProofOptions::default(), &|_, _| {});
        assert!(p.proved(), "{:?}", p.violations);
        assert_eq!(p.counts(), vec![1, 2, 0]);
        assert_eq!(p.morse_sum, p.euler_characteristic);
    }

    #[test]
    fn index_signs_decide_only_when_certain() {
        let iv = Interval::point;
        let pd = [[iv(2.0), iv(0.5)], [iv(0.5), iv(1.0)]];
        assert_eq!(certain_index(&pd), Some(0));
        let saddle = [[iv(2.0), iv(0.0)], [iv(0.0), iv(-1.0)]];
        assert_eq!(certain_index(&saddle), Some(1));
        let unsure = [[Interval::new(-1.0, 1.0), iv(0.0)], [iv(0.0), iv(1.0)]];
        assert_eq!(certain_index(&unsure), None);
        let d3 = |a: f64, b: f64, c: f64| {
            [
                [iv(a), iv(0.1), iv(0.0)],
                [iv(0.1), iv(b), iv(0.0)],
                [iv(0.0), iv(0.0), iv(c)],
            ]
        };
        assert_eq!(certain_index(&d3(1.0, 2.0, 3.0)), Some(0));
        assert_eq!(certain_index(&d3(1.0, -2.0, 3.0)), Some(1));
        assert_eq!(certain_index(&d3(-1.0, -2.0, 3.0)), Some(2));
        assert_eq!(certain_index(&d3(-1.0, -2.0, -3.0)), Some(3));
    }
}
