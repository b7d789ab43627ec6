//! RRT-Connect (Kuffner and LaValle, 2000): two trees, from the start and from the goal; each
//! iteration extends one tree one step of at most `range` toward a uniform sample, then the
//! other tree greedily toward the new node (CONNECT), and the trees swap roles. When they meet,
//! the joined path is shortened by random shortcutting.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use super::{Checker, Clock, Param, Plan, Planner, Problem, Status, Termination, dist, shortcut};

/// RRT-Connect's parameters.
#[derive(Clone, Copy, Debug)]
pub struct RrtConnect {
    /// The longest extension, as a fraction of the box's diagonal (OMPL's default range is
    /// 0.2 of the space's maximum extent).
    pub range: f64,
    /// Shortcutting rounds on the found path.
    pub shortcut_rounds: usize,
}

impl Default for RrtConnect {
    fn default() -> Self {
        RrtConnect {
            range: 0.2,
            shortcut_rounds: 200,
        }
    }
}

/// A tree of motions, with a k-d tree over its nodes for the nearest-node queries (built as
/// nodes come, each splitting on the coordinate after its parent's in the k-d tree).
struct Tree<const D: usize> {
    nodes: Vec<[f64; D]>,
    parent: Vec<usize>,
    /// k-d children of each node: below and at-or-above its splitting coordinate.
    kids: Vec<[u32; 2]>,
    /// Each node's splitting axis.
    axis: Vec<u8>,
    /// The search stack, kept between queries.
    stack: Vec<(u32, f64)>,
}

const NONE: u32 = u32::MAX;

impl<const D: usize> Tree<D> {
    fn new(root: [f64; D]) -> Self {
        Tree {
            nodes: vec![root],
            parent: vec![usize::MAX],
            kids: vec![[NONE; 2]],
            axis: vec![0],
            stack: Vec::with_capacity(64),
        }
    }

    /// The node nearest to `q` (the first of equals in a linear scan below 32 nodes).
    fn nearest(&mut self, q: &[f64; D]) -> usize {
        let d2 = |n: &[f64; D]| -> f64 { (0..D).map(|k| (n[k] - q[k]).powi(2)).sum() };
        if self.nodes.len() < 32 {
            let mut best = (f64::INFINITY, 0);
            for (i, n) in self.nodes.iter().enumerate() {
                let d = d2(n);
                if d < best.0 {
                    best = (d, i);
                }
            }
            return best.1;
        }
        let mut best = (f64::INFINITY, 0usize);
        self.stack.clear();
        self.stack.push((0, 0.0));
        while let Some((i, bound)) = self.stack.pop() {
            if bound >= best.0 {
                continue;
            }
            let i = i as usize;
            let n = &self.nodes[i];
            let d = d2(n);
            if d < best.0 {
                best = (d, i);
            }
            let ax = self.axis[i] as usize;
            let diff = q[ax] - n[ax];
            let (near, far) = if diff >= 0.0 {
                (self.kids[i][1], self.kids[i][0])
            } else {
                (self.kids[i][0], self.kids[i][1])
            };
            // Everything beyond the splitting plane is at least |diff| away.
            if far != NONE {
                self.stack.push((far, bound.max(diff * diff)));
            }
            if near != NONE {
                self.stack.push((near, bound));
            }
        }
        best.1
    }

    fn add(&mut self, q: [f64; D], parent: usize) -> usize {
        let k = self.nodes.len();
        // Descend the k-d tree to the empty slot where q belongs.
        let mut i = 0usize;
        loop {
            let ax = self.axis[i] as usize;
            let side = usize::from(q[ax] >= self.nodes[i][ax]);
            match self.kids[i][side] {
                NONE => {
                    self.kids[i][side] = k as u32;
                    self.axis.push(((ax + 1) % D) as u8);
                    break;
                }
                j => i = j as usize,
            }
        }
        self.nodes.push(q);
        self.parent.push(parent);
        self.kids.push([NONE; 2]);
        k
    }

    /// Root → node.
    fn branch(&self, mut i: usize) -> Vec<[f64; D]> {
        let mut out = Vec::new();
        while i != usize::MAX {
            out.push(self.nodes[i]);
            i = self.parent[i];
        }
        out.reverse();
        out
    }
}

enum Extend {
    Trapped,
    Advanced(usize),
    Reached(usize),
}

/// One step of at most `step` from the tree's node nearest to `q` toward `q`; `from` names
/// that node when the caller knows it.
fn extend<const D: usize>(
    t: &mut Tree<D>,
    q: &[f64; D],
    step: f64,
    c: &Checker<D>,
    from: Option<usize>,
) -> Extend {
    let near = from.unwrap_or_else(|| t.nearest(q));
    let from = t.nodes[near];
    let d = dist(&from, q);
    let (to, reached) = if d <= step {
        (*q, true)
    } else {
        (
            std::array::from_fn(|i| from[i] + (q[i] - from[i]) * step / d),
            false,
        )
    };
    if !c.segment_valid(&from, &to) {
        return Extend::Trapped;
    }
    let k = t.add(to, near);
    if reached {
        Extend::Reached(k)
    } else {
        Extend::Advanced(k)
    }
}

impl<const D: usize> Planner<D> for RrtConnect {
    fn name(&self) -> &'static str {
        "rrt_connect"
    }

    fn params(&self) -> Vec<Param> {
        vec![
            Param {
                name: "range",
                value: self.range,
                doc: "longest extension, fraction of the box's diagonal",
            },
            Param {
                name: "shortcut_rounds",
                value: self.shortcut_rounds as f64,
                doc: "random shortcutting rounds on the found path",
            },
        ]
    }

    fn solve(&self, p: &Problem<D>, stop: Termination, seed: u64) -> Plan<D> {
        let mut clock = Clock::start(stop);
        let c = Checker::new(p);
        if let Some(s) = p.check_endpoints(&c) {
            return Plan::fail(s, &clock);
        }
        let mut rng = StdRng::seed_from_u64(seed);
        if c.segment_valid(&p.start, &p.goal) {
            return Plan::with_path(Status::Exact, vec![p.start, p.goal], &clock);
        }
        let step = (self.range * p.extent()).max(c.min_step * 10.0);
        let mut a = Tree::new(p.start);
        let mut b = Tree::new(p.goal);
        let mut a_is_start = true;
        while !clock.tick() {
            let q: [f64; D] = std::array::from_fn(|i| rng.random_range(p.lo[i]..=p.hi[i]));
            let new = match extend(&mut a, &q, step, &c, None) {
                Extend::Trapped => None,
                Extend::Advanced(k) | Extend::Reached(k) => Some(k),
            };
            if let Some(k) = new {
                let target = a.nodes[k];
                // CONNECT: b steps toward the new node until it reaches or is trapped. After
                // a step, the node just added is the nearest to the target (it is `step`
                // nearer than the previous nearest, and every other node is farther than
                // that one), so only the first step searches.
                let mut last = None;
                loop {
                    match extend(&mut b, &target, step, &c, last) {
                        Extend::Advanced(j) => last = Some(j),
                        Extend::Trapped => break,
                        Extend::Reached(j) => {
                            let (sa, sb) = (a.branch(k), b.branch(j));
                            let (mut from_start, to_goal) =
                                if a_is_start { (sa, sb) } else { (sb, sa) };
                            // to_goal runs goal → meeting point: append it reversed, without
                            // the meeting point twice.
                            from_start.extend(to_goal.into_iter().rev().skip(1));
                            shortcut(&mut from_start, &c, self.shortcut_rounds, &mut rng);
                            return Plan::with_path(Status::Exact, from_start, &clock);
                        }
                    }
                }
            }
            std::mem::swap(&mut a, &mut b);
            a_is_start = !a_is_start;
        }
        Plan::fail(Status::Timeout, &clock)
    }
}
