//! The probabilistic roadmap (Kavraki, Švestka, Latombe and Overmars, 1996), in its lazy form
//! by default (Bohlin and Kavraki, 2000).
//!
//! The roadmap starts with the start and the goal. Each round adds `samples_per_round` valid
//! uniform samples of the box and joins each new node to its `k` nearest nodes. Then:
//!
//! - **lazy** (`lazy = 1`, the default): edges are added *unchecked*. A shortest path from the
//!   start to the goal over the edges not yet known to collide is searched (A* of the
//!   `pathfinding` crate, Euclidean lengths); its unchecked edges are checked in order from
//!   the start, the first colliding one is removed and the search repeats, until a path whose
//!   every edge is free is found (the plan) or none is left (the next round).
//! - **eager** (`lazy = 0`): every candidate edge is checked before it enters the roadmap, and
//!   the shortest path is searched once per round.
//!
//! The path found is shortened by the shared random [`shortcut`]. Lazy is the default
//! because a point robot's checker here is exact but comparatively costly (conservative
//! advancement along each segment): a round adds hundreds of edges and only the few on
//! candidate paths are ever checked. Measured on OMPL's 70-circle world over 10 queries
//! (`tests/it/planner_contract.rs`, `prm_lazy_checks_fewer_edges_than_eager`): lazy, a median of
//! 60 edge checks and 2.4–4.4 ms (two runs on a shared machine); eager ([`Prm::eager`]), 601
//! checks and 7.2 ms in both. One iteration of the [`Termination`] is one sample drawn.

use pathfinding::prelude::astar;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use super::{Checker, Clock, Param, Plan, Planner, Problem, Status, Termination, dist, shortcut};

/// The roadmap's parameters.
#[derive(Clone, Copy, Debug)]
pub struct Prm {
    /// Check edges only on candidate paths (lazy PRM) rather than when they are added.
    pub lazy: bool,
    /// Valid samples added per round before the roadmap is searched.
    pub samples_per_round: usize,
    /// Each new node is joined to this many nearest nodes.
    pub k: usize,
    /// Shortcutting rounds on the found path.
    pub shortcut_rounds: usize,
}

impl Default for Prm {
    fn default() -> Self {
        Prm {
            lazy: true,
            samples_per_round: 100,
            k: 10,
            shortcut_rounds: 200,
        }
    }
}

impl Prm {
    /// The eager (non-lazy) roadmap with the default sizes.
    pub fn eager() -> Self {
        Prm {
            lazy: false,
            ..Prm::default()
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Edge {
    Unknown,
    Free,
    Blocked,
}

/// The roadmap: nodes and, per node, its neighbours with the edge's state.
struct Roadmap<const D: usize> {
    nodes: Vec<[f64; D]>,
    adj: Vec<Vec<(usize, Edge)>>,
}

impl<const D: usize> Roadmap<D> {
    fn add_node(&mut self, q: [f64; D]) -> usize {
        self.nodes.push(q);
        self.adj.push(Vec::new());
        self.nodes.len() - 1
    }

    fn add_edge(&mut self, a: usize, b: usize, e: Edge) {
        self.adj[a].push((b, e));
        self.adj[b].push((a, e));
    }

    fn set(&mut self, a: usize, b: usize, e: Edge) {
        for (n, s) in self.adj[a].iter_mut() {
            if *n == b {
                *s = e;
            }
        }
        for (n, s) in self.adj[b].iter_mut() {
            if *n == a {
                *s = e;
            }
        }
    }

    fn state(&self, a: usize, b: usize) -> Edge {
        self.adj[a]
            .iter()
            .find(|(n, _)| *n == b)
            .map_or(Edge::Blocked, |(_, s)| *s)
    }

    /// The `k` nearest nodes among the first `upto`, excluding `i`, nearest first (ties by
    /// index, so the order is deterministic).
    fn nearest(&self, i: usize, upto: usize, k: usize) -> Vec<usize> {
        let q = &self.nodes[i];
        let mut d: Vec<(f64, usize)> = (0..upto)
            .filter(|&j| j != i)
            .map(|j| {
                let n = &self.nodes[j];
                ((0..D).map(|a| (n[a] - q[a]).powi(2)).sum::<f64>(), j)
            })
            .collect();
        let k = k.min(d.len());
        if k == 0 {
            return Vec::new();
        }
        let cmp = |a: &(f64, usize), b: &(f64, usize)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        d.select_nth_unstable_by(k - 1, cmp);
        d.truncate(k);
        d.sort_by(cmp);
        d.into_iter().map(|(_, j)| j).collect()
    }

    /// The shortest path from node 0 to node 1 over edges not known to be blocked.
    fn shortest(&self, unit: f64) -> Option<Vec<usize>> {
        // Integer costs for A*: edge lengths rounded up, the heuristic rounded down, so the
        // heuristic stays admissible.
        let goal = self.nodes[1];
        astar(
            &0usize,
            |&i| {
                self.adj[i]
                    .iter()
                    .filter(|(_, e)| *e != Edge::Blocked)
                    .map(move |&(j, _)| {
                        (
                            j,
                            (dist(&self.nodes[i], &self.nodes[j]) / unit).ceil() as u64,
                        )
                    })
                    .collect::<Vec<_>>()
            },
            |&i| (dist(&self.nodes[i], &goal) / unit).floor() as u64,
            |&i| i == 1,
        )
        .map(|(p, _)| p)
    }
}

impl<const D: usize> Planner<D> for Prm {
    fn name(&self) -> &'static str {
        "prm"
    }

    fn params(&self) -> Vec<Param> {
        vec![
            Param {
                name: "lazy",
                value: if self.lazy { 1.0 } else { 0.0 },
                doc: "1: check edges only on candidate paths (lazy PRM); 0: check every edge when it is added",
            },
            Param {
                name: "samples_per_round",
                value: self.samples_per_round as f64,
                doc: "valid samples added to the roadmap before each search",
            },
            Param {
                name: "k",
                value: self.k as f64,
                doc: "nearest nodes each new node is joined to",
            },
            Param {
                name: "shortcut_rounds",
                value: self.shortcut_rounds as f64,
                doc: "random shortcutting rounds on the found path",
            },
        ]
    }

    fn solve(&self, p: &Problem<D>, stop: Termination, seed: u64) -> Plan<D> {
        self.solve_counting(p, stop, seed).0
    }
}

impl Prm {
    /// [`Planner::solve`], also returning how many edges were checked (to compare the lazy
    /// and eager roadmaps).
    pub fn solve_counting<const D: usize>(
        &self,
        p: &Problem<D>,
        stop: Termination,
        seed: u64,
    ) -> (Plan<D>, usize) {
        let mut clock = Clock::start(stop);
        let c = Checker::new(p);
        if let Some(s) = p.check_endpoints(&c) {
            return (Plan::fail(s, &clock), 0);
        }
        let mut rng = StdRng::seed_from_u64(seed);
        let mut checked = 1usize;
        if c.segment_valid(&p.start, &p.goal) {
            return (
                Plan::with_path(Status::Exact, vec![p.start, p.goal], &clock),
                checked,
            );
        }
        let unit = 1e-9 * p.extent().max(1e-9);
        let k = self.k.max(1);
        let per_round = self.samples_per_round.max(1);
        let mut g = Roadmap {
            nodes: Vec::new(),
            adj: Vec::new(),
        };
        g.add_node(p.start);
        g.add_node(p.goal);
        let mut first_new = 0usize;
        loop {
            // A round of samples.
            let mut added = 0;
            while added < per_round {
                if clock.tick() {
                    return (Plan::fail(Status::Timeout, &clock), checked);
                }
                let q: [f64; D] = std::array::from_fn(|i| rng.random_range(p.lo[i]..=p.hi[i]));
                if c.is_valid(&q) {
                    g.add_node(q);
                    added += 1;
                }
            }
            // Join the new nodes (and, in the first round, the start and goal) to their `k`
            // nearest nodes; an eager roadmap keeps a colliding edge as blocked, so it is
            // checked once.
            let n = g.nodes.len();
            for i in first_new..n {
                for j in g.nearest(i, n, k) {
                    if g.adj[i].iter().any(|(m, _)| *m == j) {
                        continue; // joined from j's side already
                    }
                    let e = if self.lazy {
                        Edge::Unknown
                    } else {
                        checked += 1;
                        if c.segment_valid(&g.nodes[i], &g.nodes[j]) {
                            Edge::Free
                        } else {
                            Edge::Blocked
                        }
                    };
                    g.add_edge(i, j, e);
                }
            }
            first_new = n;
            // Search; lazily check the candidate path's edges from the start.
            while let Some(path) = g.shortest(unit) {
                let mut ok = true;
                for w in path.windows(2) {
                    if g.state(w[0], w[1]) == Edge::Unknown {
                        checked += 1;
                        if c.segment_valid(&g.nodes[w[0]], &g.nodes[w[1]]) {
                            g.set(w[0], w[1], Edge::Free);
                        } else {
                            g.set(w[0], w[1], Edge::Blocked);
                            ok = false;
                            break;
                        }
                    }
                }
                if ok {
                    let mut pts: Vec<[f64; D]> = path.iter().map(|&i| g.nodes[i]).collect();
                    shortcut(&mut pts, &c, self.shortcut_rounds, &mut rng);
                    return (Plan::with_path(Status::Exact, pts, &clock), checked);
                }
                if clock.elapsed() > stop.time_s {
                    return (Plan::fail(Status::Timeout, &clock), checked);
                }
            }
        }
    }
}
