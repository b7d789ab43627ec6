//! The joint-space lattice of [`super::build`], for two and three joints alike: its nodes,
//! the connected components of labelled nodes, their border and deep nodes, and the rays
//! from a centre through a component.

use rayon::prelude::*;

/// A lattice of the joint box: the node with integer coordinates `c` is at `lo + c·h`; nodes
/// are numbered row by row, the last coordinate fastest (`i·n1 + j` in 2-D,
/// `(i·n1 + j)·n2 + k` in 3-D).
pub(super) struct Lattice<const D: usize> {
    pub n: [usize; D],
    pub lo: [f64; D],
    pub h: f64,
}

impl<const D: usize> Lattice<D> {
    pub fn len(&self) -> usize {
        self.n.iter().product()
    }

    /// The integer coordinates of node `k`.
    pub fn coords(&self, mut k: usize) -> [usize; D] {
        let mut c = [0; D];
        for a in (0..D).rev() {
            c[a] = k % self.n[a];
            k /= self.n[a];
        }
        c
    }

    /// The node at integer coordinates `c`, if it is in the lattice.
    pub fn index(&self, c: [isize; D]) -> Option<usize> {
        if (0..D).any(|a| c[a] < 0 || c[a] >= self.n[a] as isize) {
            return None;
        }
        Some((0..D).fold(0, |k, a| k * self.n[a] + c[a] as usize))
    }

    /// The node `c + d`, if it is in the lattice.
    pub fn step(&self, c: [usize; D], d: &[isize; D]) -> Option<usize> {
        self.index(std::array::from_fn(|a| c[a] as isize + d[a]))
    }

    pub fn point(&self, k: usize) -> [f64; D] {
        let c = self.coords(k);
        std::array::from_fn(|a| self.lo[a] + c[a] as f64 * self.h)
    }

    /// The node nearest `q`, if it is in the lattice.
    pub fn nearest(&self, q: &[f64; D]) -> Option<usize> {
        self.index(std::array::from_fn(|a| {
            ((q[a] - self.lo[a]) / self.h).round() as isize
        }))
    }
}

/// The `2·D` axis neighbours, `−e_0, +e_0, −e_1, …`.
pub(super) fn axis_neighbours<const D: usize>() -> Vec<[isize; D]> {
    (0..D)
        .flat_map(|a| [-1, 1].map(|s| std::array::from_fn(|b| if b == a { s } else { 0 })))
        .collect()
}

/// All `3^D − 1` neighbours, in lexicographic order.
pub(super) fn all_neighbours<const D: usize>() -> Vec<[isize; D]> {
    let mut out: Vec<[isize; D]> = vec![[0; D]];
    for a in 0..D {
        out = out
            .into_iter()
            .flat_map(|d| {
                [-1, 0, 1].map(|s| {
                    let mut e = d;
                    e[a] = s;
                    e
                })
            })
            .collect();
    }
    out.retain(|d| d.iter().any(|&x| x != 0));
    out
}

/// The components of the labelled nodes (`labels[k] != 0`) connected through `links`: each
/// node's component (`usize::MAX` for none), and each component's nodes in breadth-first
/// order.
pub(super) fn components<const D: usize>(
    lat: &Lattice<D>,
    labels: &[u64],
    links: &[[isize; D]],
) -> (Vec<usize>, Vec<Vec<usize>>) {
    let mut comp = vec![usize::MAX; lat.len()];
    let mut comps: Vec<Vec<usize>> = Vec::new();
    for start in 0..lat.len() {
        if labels[start] == 0 || comp[start] != usize::MAX {
            continue;
        }
        let id = comps.len();
        let mut members = vec![start];
        comp[start] = id;
        let mut head = 0;
        while head < members.len() {
            let c = lat.coords(members[head]);
            head += 1;
            for d in links {
                let Some(kk) = lat.step(c, d) else {
                    continue;
                };
                if labels[kk] != 0 && comp[kk] == usize::MAX {
                    comp[kk] = id;
                    members.push(kk);
                }
            }
        }
        comps.push(members);
    }
    (comp, comps)
}

/// One component of labelled nodes, as its star's fit sees it.
pub(super) struct Component<'a, const D: usize> {
    pub lat: &'a Lattice<D>,
    /// Every node's component ([`components`]).
    pub comp: &'a [usize],
    /// This one's.
    pub id: usize,
    /// Its nodes.
    pub members: &'a [usize],
    /// Their points.
    pub pts: &'a [[f64; D]],
}

/// The border of component `c` (its nodes missing an axis neighbour in it) and its deep
/// nodes: those at least half as far from the border as the deepest, as indices into
/// `c.pts`. `dist` measures the depth.
pub(super) fn border_and_deep<const D: usize>(
    c: &Component<D>,
    dist: fn(&[f64; D], &[f64; D]) -> f64,
) -> (Vec<[f64; D]>, Vec<usize>) {
    let Component {
        lat,
        comp,
        id,
        members,
        pts,
    } = *c;
    let axes = axis_neighbours::<D>();
    let border: Vec<[f64; D]> = members
        .iter()
        .zip(pts)
        .filter(|(k, _)| {
            let at = lat.coords(**k);
            !axes
                .iter()
                .all(|d| lat.step(at, d).is_some_and(|kk| comp[kk] == id))
        })
        .map(|(_, p)| *p)
        .collect();
    let depth: Vec<f64> = pts
        .par_iter()
        .map(|p| {
            border
                .iter()
                .map(|b| dist(p, b))
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let deepest = depth.iter().copied().fold(0.0, f64::max);
    let deep: Vec<usize> = (0..pts.len())
        .filter(|&i| depth[i] >= 0.5 * deepest)
        .collect();
    (border, deep)
}

/// The fraction of `dirs` whose ray from `center` (up to `req`, per direction) meets
/// component `c` in one interval from the centre: nearest-node lookups every half spacing, where a
/// re-entry after more than two spacings outside breaks the interval (shorter gaps are
/// lattice flicker along a grazing ray). 1 when the sampled component is star-shaped about
/// the centre.
pub(super) fn star_rays<const D: usize>(
    c: &Component<D>,
    center: [f64; D],
    dirs: &[[f64; D]],
    req: &[f64],
) -> f64 {
    let (lat, comp, id) = (c.lat, c.comp, c.id);
    let single = dirs
        .iter()
        .zip(req)
        .filter(|(u, r)| {
            let mut out_run: Option<f64> = None;
            let mut t = 0.0;
            while t <= **r {
                let q: [f64; D] = std::array::from_fn(|a| center[a] + t * u[a]);
                let inside = lat.nearest(&q).is_some_and(|k| comp[k] == id);
                match (inside, out_run) {
                    (true, Some(run)) if run > 2.0 * lat.h => return false,
                    (true, _) => out_run = Some(0.0),
                    (false, Some(run)) => out_run = Some(run + 0.5 * lat.h),
                    (false, None) => out_run = Some(0.5 * lat.h),
                }
                t += 0.5 * lat.h;
            }
            true
        })
        .count();
    single as f64 / dirs.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbering_and_neighbours() {
        let lat = Lattice {
            n: [3, 4, 5],
            lo: [0.0; 3],
            h: 1.0,
        };
        for k in 0..lat.len() {
            let c = lat.coords(k);
            assert_eq!(lat.index(c.map(|x| x as isize)), Some(k));
            assert_eq!(k, (c[0] * 4 + c[1]) * 5 + c[2]);
        }
        assert_eq!(lat.index([0, -1, 0]), None);
        assert_eq!(
            axis_neighbours::<3>(),
            vec![
                [-1, 0, 0],
                [1, 0, 0],
                [0, -1, 0],
                [0, 1, 0],
                [0, 0, -1],
                [0, 0, 1]
            ]
        );
        assert_eq!(
            all_neighbours::<2>(),
            vec![
                [-1, -1],
                [-1, 0],
                [-1, 1],
                [0, -1],
                [0, 1],
                [1, -1],
                [1, 0],
                [1, 1]
            ]
        );
    }
}
