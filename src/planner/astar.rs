//! A* on an occupancy grid (`pathfinding::directed::astar`): the box cut into cubic cells,
//! `cells` along its longest side; a cell is free when its centre is valid, a move (to any
//! of the 8 neighbours in 2-D, 26 in 3-D) when the segment between the centres is valid
//! (the shared [`Checker`], so no move cuts a corner of an obstacle). Costs are Euclidean,
//! the heuristic the straight-line distance (admissible: the path is optimal on the grid).
//! The start and goal join the grid through their nearest cell with a valid segment; the
//! returned path drops collinear grid points and is not smoothed further.

use std::cell::RefCell;
use std::collections::HashMap;

use super::{Checker, Clock, Param, Plan, Planner, Problem, Status, Termination};

/// A*'s parameters.
#[derive(Clone, Copy, Debug)]
pub struct AStar {
    /// Cells along the box's longest side.
    pub cells: usize,
}

impl Default for AStar {
    fn default() -> Self {
        AStar { cells: 200 }
    }
}

type Cell<const D: usize> = [i64; D];

struct Grid<'a, const D: usize> {
    lo: [f64; D],
    h: f64,
    n: [i64; D],
    c: Checker<'a, D>,
    free: RefCell<HashMap<Cell<D>, bool>>,
}

impl<const D: usize> Grid<'_, D> {
    fn centre(&self, k: &Cell<D>) -> [f64; D] {
        std::array::from_fn(|i| self.lo[i] + (k[i] as f64 + 0.5) * self.h)
    }

    fn inside(&self, k: &Cell<D>) -> bool {
        (0..D).all(|i| k[i] >= 0 && k[i] < self.n[i])
    }

    fn is_free(&self, k: &Cell<D>) -> bool {
        if !self.inside(k) {
            return false;
        }
        if let Some(&f) = self.free.borrow().get(k) {
            return f;
        }
        let f = self.c.is_valid(&self.centre(k));
        self.free.borrow_mut().insert(*k, f);
        f
    }

    fn cell_of(&self, q: &[f64; D]) -> Cell<D> {
        std::array::from_fn(|i| {
            (((q[i] - self.lo[i]) / self.h).floor() as i64).clamp(0, self.n[i] - 1)
        })
    }

    /// The cells around `q` (its own and the neighbours), nearest first, with a valid
    /// segment from `q`.
    fn entry(&self, q: &[f64; D]) -> Option<Cell<D>> {
        let k0 = self.cell_of(q);
        let mut near: Vec<(f64, Cell<D>)> = offsets::<D>(2)
            .into_iter()
            .map(|o| std::array::from_fn(|i| k0[i] + o[i]))
            .filter(|k| self.is_free(k))
            .map(|k| (super::dist(q, &self.centre(&k)), k))
            .collect();
        near.sort_by(|a, b| a.0.total_cmp(&b.0));
        near.into_iter()
            .find(|(_, k)| self.c.segment_valid(q, &self.centre(k)))
            .map(|x| x.1)
    }
}

/// Every offset in `{-r..=r}^D` but zero.
fn offsets<const D: usize>(r: i64) -> Vec<[i64; D]> {
    let side = 2 * r + 1;
    let total = side.pow(D as u32);
    (0..total)
        .map(|mut x| {
            std::array::from_fn(|_| {
                let v = x % side - r;
                x /= side;
                v
            })
        })
        .filter(|o: &[i64; D]| o.iter().any(|&v| v != 0))
        .collect()
}

/// Cost unit: a thousandth of a cell.
const UNIT: f64 = 1000.0;

impl<const D: usize> Planner<D> for AStar {
    fn name(&self) -> &'static str {
        "astar"
    }

    fn params(&self) -> Vec<Param> {
        vec![Param {
            name: "cells",
            value: self.cells as f64,
            doc: "grid cells along the box's longest side",
        }]
    }

    fn solve(&self, p: &Problem<D>, stop: Termination, _seed: u64) -> Plan<D> {
        let mut clock = Clock::start(stop);
        let c = Checker::new(p);
        if let Some(s) = p.check_endpoints(&c) {
            return Plan::fail(s, &clock);
        }
        if c.segment_valid(&p.start, &p.goal) {
            return Plan::with_path(Status::Exact, vec![p.start, p.goal], &clock);
        }
        let longest = (0..D).map(|i| p.hi[i] - p.lo[i]).fold(0.0, f64::max);
        let h = longest / self.cells.max(2) as f64;
        let grid = Grid {
            lo: p.lo,
            h,
            n: std::array::from_fn(|i| (((p.hi[i] - p.lo[i]) / h).ceil() as i64).max(1)),
            c,
            free: RefCell::new(HashMap::new()),
        };
        let (Some(ks), Some(kg)) = (grid.entry(&p.start), grid.entry(&p.goal)) else {
            return Plan::fail(Status::Infeasible, &clock);
        };
        let moves: Vec<([i64; D], u64)> = offsets::<D>(1)
            .into_iter()
            .map(|o| {
                let l = o.iter().map(|&v| (v * v) as f64).sum::<f64>().sqrt();
                (o, (l * UNIT).round() as u64)
            })
            .collect();
        let mut stopped = false;
        let found = pathfinding::directed::astar::astar(
            &ks,
            |k| {
                if stopped || clock.tick() {
                    stopped = true;
                    return Vec::new();
                }
                let from = grid.centre(k);
                moves
                    .iter()
                    .filter_map(|(o, cost)| {
                        let n: Cell<D> = std::array::from_fn(|i| k[i] + o[i]);
                        (grid.is_free(&n) && grid.c.segment_valid(&from, &grid.centre(&n)))
                            .then_some((n, *cost))
                    })
                    .collect::<Vec<_>>()
            },
            |k| {
                let d = (0..D)
                    .map(|i| ((k[i] - kg[i]) as f64).powi(2))
                    .sum::<f64>()
                    .sqrt();
                (d * UNIT).floor() as u64
            },
            |k| *k == kg,
        );
        let Some((cells, _)) = found else {
            let s = if stopped {
                Status::Timeout
            } else {
                Status::Infeasible
            };
            return Plan::fail(s, &clock);
        };
        let mut path = vec![p.start];
        for (i, k) in cells.iter().enumerate() {
            // Keep a grid point only where the direction changes.
            let turn = i == 0 || i + 1 == cells.len() || {
                let (a, b) = (cells[i - 1], cells[i + 1]);
                (0..D).any(|d| k[d] - a[d] != b[d] - k[d])
            };
            if turn {
                path.push(grid.centre(k));
            }
        }
        path.push(p.goal);
        Plan::with_path(Status::Exact, path, &clock)
    }
}
