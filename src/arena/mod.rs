//! The planner arena: the same problems (a world, seeded random starts, its destination), the
//! same validity checker and the same termination for every planner, and one row of
//! measurements per planner and trial; statistics per planner and world (success with a
//! Wilson 95 % interval, medians and interquartile ranges); the rows as CSV and the summary
//! as a Markdown report. Planners do not know they are compared: the arena only calls
//! [`Planner::solve`].

pub mod ompl_log;
pub mod plot;
pub mod suites;

use serde::{Deserialize, Serialize};

use crate::certify::Tuned;
use crate::planner::disturb::{Impulses, Recovery};
use crate::planner::execute::{self, Execution};
use crate::planner::{Checker, Plan, Planner, Problem, Status, Termination, by_name};
use crate::world::{Actuation, World};

/// JSON has no NaN (serde_json writes it as `null`): read `null` back as NaN.
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// [`nan_if_null`] for a `[median, q1, q3]` triple.
fn nan3_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<(f64, f64, f64), D::Error> {
    let (a, b, c) = <(Option<f64>, Option<f64>, Option<f64>)>::deserialize(d)?;
    let n = |x: Option<f64>| x.unwrap_or(f64::NAN);
    Ok((n(a), n(b), n(c)))
}

/// One trial of one planner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trial {
    /// The world's name.
    pub world: String,
    /// The planner's name.
    pub planner: String,
    /// Trial index (the same start for every planner).
    pub trial: usize,
    /// The planner's seed.
    pub seed: u64,
    /// How it ended.
    pub status: Status,
    /// An exact plan with no contact.
    pub solved: bool,
    /// Whether the path touches a true shape (clearance ≤ 0 somewhere).
    pub contact: bool,
    /// Planning wall time, s.
    #[serde(deserialize_with = "nan_if_null")]
    pub time_s: f64,
    /// Path length.
    #[serde(deserialize_with = "nan_if_null")]
    pub length: f64,
    /// Smallest clearance along the path (NaN without a path).
    #[serde(deserialize_with = "nan_if_null")]
    pub min_clearance: f64,
    /// OMPL's smoothness: `Σ (2 (π − θ_i) / (a_i + b_i))²` over the path's interior
    /// waypoints (θ_i the angle at waypoint i, a_i and b_i its segments); 0 for a straight path.
    #[serde(deserialize_with = "nan_if_null")]
    pub smoothness: f64,
    /// Waypoints.
    pub waypoints: usize,
    /// Iterations of the planner's main loop.
    pub iterations: usize,
    /// Distance from the path's end to the goal (NaN without a path).
    #[serde(deserialize_with = "nan_if_null")]
    pub end_gap: f64,
    /// Seconds from the query to the first command (a planned path's planning time; one
    /// evaluation for a feedback law).
    #[serde(deserialize_with = "nan_if_null")]
    pub first_command_s: f64,
    /// Whether the executed motion (same plant, same limits) came to the goal.
    pub exec_reached: bool,
    /// Whether the executed motion touched a true shape.
    pub exec_contact: bool,
    /// Execution time to the goal (or until it gave up), simulated s.
    #[serde(deserialize_with = "nan_if_null")]
    pub exec_time_s: f64,
    /// Length of the executed motion.
    #[serde(deserialize_with = "nan_if_null")]
    pub exec_length: f64,
    /// Smallest clearance along the executed motion.
    #[serde(deserialize_with = "nan_if_null")]
    pub exec_min_clearance: f64,
    /// Time-averaged clearance along the executed motion.
    #[serde(deserialize_with = "nan_if_null")]
    pub exec_mean_clearance: f64,
    /// Peak `|u|` of the execution, m/s².
    #[serde(deserialize_with = "nan_if_null")]
    pub max_u: f64,
    /// `∫|u| dt` of the execution, m/s.
    #[serde(deserialize_with = "nan_if_null")]
    pub effort: f64,
    /// `∫|u̇|² dt` of the execution, m²/s⁵.
    #[serde(deserialize_with = "nan_if_null")]
    pub jerk: f64,
    /// Seconds the plant clipped the command.
    #[serde(deserialize_with = "nan_if_null")]
    pub saturated_s: f64,
    /// Kicks that hit the execution (0 when undisturbed; see [`crate::planner::disturb`]).
    pub disturbances: usize,
    /// Kicks after which the motion came to the goal without touching a true shape.
    pub recoveries: usize,
    /// Times the executor planned again after a kick.
    pub replans: usize,
    /// Wall time of those plans, s.
    #[serde(deserialize_with = "nan_if_null")]
    pub replan_s: f64,
    /// The plan's path, one point (D coordinates) per waypoint, for the plots; not in the
    /// CSV or JSON.
    #[serde(skip)]
    pub path: Vec<Vec<f64>>,
}

/// OMPL's path smoothness (see [`Trial::smoothness`]).
pub fn smoothness<const D: usize>(p: &[[f64; D]]) -> f64 {
    let mut s = 0.0;
    for w in p.windows(3) {
        let a = crate::planner::dist(&w[0], &w[1]);
        let b = crate::planner::dist(&w[1], &w[2]);
        if a <= 0.0 || b <= 0.0 {
            continue;
        }
        let dot: f64 = (0..D)
            .map(|i| (w[1][i] - w[0][i]) * (w[2][i] - w[1][i]))
            .sum();
        // θ: the interior angle at w[1]; a straight continuation is θ = π.
        let turn = (dot / (a * b)).clamp(-1.0, 1.0).acos();
        let theta = std::f64::consts::PI - turn;
        let k = 2.0 * (std::f64::consts::PI - theta) / (a + b);
        s += k * k;
    }
    s
}

/// Measure one plan and its execution.
#[allow(clippy::too_many_arguments)]
pub fn measure<const D: usize>(
    p: &Problem<D>,
    plan: &Plan<D>,
    exec: &Execution<D>,
    first_command_s: f64,
    world: &str,
    planner: &str,
    trial: usize,
    seed: u64,
) -> Trial {
    let c = Checker::new(p);
    let has_path = !plan.path.is_empty();
    let min_clearance = if has_path {
        c.path_clearance(&plan.path)
    } else {
        f64::NAN
    };
    let contact = has_path && !(min_clearance > 0.0);
    let end_gap = plan
        .path
        .last()
        .map_or(f64::NAN, |e| crate::planner::dist(e, &p.goal));
    Trial {
        world: world.to_string(),
        planner: planner.to_string(),
        trial,
        seed,
        status: plan.status,
        solved: plan.status == Status::Exact && !contact && exec.reached && !exec.contact,
        contact,
        time_s: plan.time_s,
        length: plan.length,
        min_clearance,
        smoothness: smoothness(&plan.path),
        waypoints: plan.path.len(),
        iterations: plan.iterations,
        end_gap,
        first_command_s,
        exec_reached: exec.reached,
        exec_contact: exec.contact,
        exec_time_s: exec.time_s,
        exec_length: exec.length,
        exec_min_clearance: exec.min_clearance,
        exec_mean_clearance: exec.mean_clearance,
        max_u: exec.max_u,
        effort: exec.effort,
        jerk: exec.jerk,
        saturated_s: exec.saturated_s,
        disturbances: 0,
        recoveries: 0,
        replans: 0,
        replan_s: 0.0,
        path: if exec.trajectory.is_empty() {
            &plan.path
        } else {
            &exec.trajectory
        }
        .iter()
        .map(|q| q.to_vec())
        .collect(),
    }
}

/// Arena settings.
#[derive(Clone, Debug)]
pub struct ArenaOptions {
    /// Planner names.
    pub planners: Vec<String>,
    /// Trials per world (starts).
    pub trials: usize,
    /// Seed of the starts and of the planners (trial `i` uses `seed + i`).
    pub seed: u64,
    /// Every planner's termination.
    pub stop: Termination,
    /// Actuation limits overriding the worlds' (unset: the world's `[limits]`, else the
    /// defaults of [`crate::planner::execute::resolve`]).
    pub limits: Actuation,
    /// Kicks during every execution (`None`: undisturbed runs).
    pub disturb: Option<Impulses>,
}

/// Run every planner on `trials` seeded starts of `world` (at rest, free for the navigation
/// function too, so every planner gets the same starts), calling `progress` after each plan.
pub fn run_world<const D: usize>(
    world: &World<D>,
    tuned: &Tuned<D>,
    o: &ArenaOptions,
    progress: &mut dyn FnMut(),
) -> Result<Vec<Trial>, String> {
    let starts = starts(world, tuned, o);
    let planners = planners(tuned, o)?;
    let mut out = Vec::new();
    for i in 0..starts.len() {
        out.extend(run_trial(world, &planners, o, &starts, i, progress)?);
    }
    Ok(out)
}

/// The planners of `o`, by name, with `tuned` for the navigation function's.
pub fn planners<'a, const D: usize>(
    tuned: &'a Tuned<D>,
    o: &ArenaOptions,
) -> Result<Vec<Box<dyn Planner<D> + 'a>>, String> {
    o.planners
        .iter()
        .map(|n| by_name::<D>(n, Some(tuned)))
        .collect()
}

/// The arena's starts for `world`: `o.trials` seeded random points at rest, free for the
/// navigation function too. Trial `i` starts at element `i`, wherever it runs (in process or
/// on a remote service with the same world and options).
pub fn starts<const D: usize>(
    world: &World<D>,
    tuned: &Tuned<D>,
    o: &ArenaOptions,
) -> Vec<[f64; D]> {
    crate::sim::random_free_starts(
        world,
        &tuned.nav,
        tuned.region.lo,
        tuned.region.hi,
        o.trials,
        o.seed,
        1e-2 * tuned.region.scale,
    )
}

/// Trial `i` of the arena: every planner (see [`planners`]) from `starts[i]` (see
/// [`starts`]), with the seed `o.seed + i`; one row per planner, in the order of
/// `o.planners`.
pub fn run_trial<const D: usize>(
    world: &World<D>,
    planners: &[Box<dyn Planner<D> + '_>],
    o: &ArenaOptions,
    starts: &[[f64; D]],
    i: usize,
    progress: &mut dyn FnMut(),
) -> Result<Vec<Trial>, String> {
    let s = starts
        .get(i)
        .ok_or_else(|| format!("trial {i}: {} has only {} starts", world.name, starts.len()))?;
    let p = Problem::new(world, *s, world.destination).with_limits(o.limits);
    let seed = o.seed.wrapping_add(i as u64);
    let mut out = Vec::new();
    for (pl, name) in planners.iter().zip(&o.planners) {
        let plan = pl.solve(&p, o.stop, seed);
        let (exec, rec) = match &o.disturb {
            None => (execute::execute(&**pl, &p, &plan), Recovery::default()),
            Some(d) => {
                execute::execute_disturbed(&**pl, &p, &plan, &d.schedule(&p, seed), o.stop, seed)
            }
        };
        let first = execute::first_command_s(&**pl, &p, &plan);
        let mut t = measure(&p, &plan, &exec, first, &world.name, name, i, seed);
        (t.disturbances, t.recoveries) = (rec.disturbances, rec.recoveries);
        (t.replans, t.replan_s) = (rec.replans, rec.replan_s);
        out.push(t);
        progress();
    }
    Ok(out)
}

/// Wilson's 95 % score interval of `k` successes in `n`.
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_985;
    let (n, p) = (n as f64, k as f64 / n as f64);
    let d = 1.0 + z * z / n;
    let c = (p + z * z / (2.0 * n)) / d;
    let h = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / d;
    ((c - h).max(0.0), (c + h).min(1.0))
}

/// Median and interquartile range (linear interpolation), NaN-free values only.
pub fn median_iqr(v: &[f64]) -> (f64, f64, f64) {
    let mut v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| crate::stats::quantile_linear(&v, p);
    (q(0.5), q(0.25), q(0.75))
}

/// One planner on one world, summarised.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The world.
    pub world: String,
    /// The planner.
    pub planner: String,
    /// Trials.
    pub trials: usize,
    /// Solved (exact, no contact).
    pub solved: usize,
    /// Wilson 95 % interval of the success rate.
    pub success_ci: (f64, f64),
    /// Plans that touched a true shape.
    pub contacts: usize,
    /// Plans that stalled or ended short (`approximate`).
    pub approximate: usize,
    /// Median, first and third quartile of the planning time of solved trials, s.
    #[serde(deserialize_with = "nan3_if_null")]
    pub time_s: (f64, f64, f64),
    /// The same for the path length of solved trials.
    #[serde(deserialize_with = "nan3_if_null")]
    pub length: (f64, f64, f64),
    /// The same for the minimum clearance of solved trials.
    #[serde(deserialize_with = "nan3_if_null")]
    pub min_clearance: (f64, f64, f64),
    /// The same for the smoothness of solved trials.
    #[serde(deserialize_with = "nan3_if_null")]
    pub smoothness: (f64, f64, f64),
    /// Executions that touched a true shape.
    pub exec_contacts: usize,
    /// Median and quartiles of the time to the first command, s (every trial).
    #[serde(deserialize_with = "nan3_if_null")]
    pub first_command_s: (f64, f64, f64),
    /// The same for the execution time of solved trials, s.
    #[serde(deserialize_with = "nan3_if_null")]
    pub exec_time_s: (f64, f64, f64),
    /// The same for the executed motion's minimum clearance (solved trials).
    #[serde(deserialize_with = "nan3_if_null")]
    pub exec_min_clearance: (f64, f64, f64),
    /// The same for the peak command (solved trials), m/s².
    #[serde(deserialize_with = "nan3_if_null")]
    pub max_u: (f64, f64, f64),
    /// The same for the effort `∫|u| dt` (solved trials), m/s.
    #[serde(deserialize_with = "nan3_if_null")]
    pub effort: (f64, f64, f64),
    /// The same for `∫|u̇|² dt` (solved trials).
    #[serde(deserialize_with = "nan3_if_null")]
    pub jerk: (f64, f64, f64),
    /// Executions that came to the goal (every trial).
    pub exec_reached: usize,
    /// Kicks over every trial.
    pub disturbances: usize,
    /// Kicks recovered from, over every trial.
    pub recoveries: usize,
    /// Replans over every trial.
    pub replans: usize,
    /// Median and quartiles of the replanning wall time of the trials that replanned, s.
    #[serde(deserialize_with = "nan3_if_null")]
    pub replan_s: (f64, f64, f64),
}

/// Summaries per (world, planner), in the order of first appearance.
pub fn summarise(rows: &[Trial]) -> Vec<Summary> {
    let mut keys: Vec<(String, String)> = Vec::new();
    for r in rows {
        let k = (r.world.clone(), r.planner.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys.into_iter()
        .map(|(w, p)| {
            let mine: Vec<&Trial> = rows
                .iter()
                .filter(|r| r.world == w && r.planner == p)
                .collect();
            let ok: Vec<&&Trial> = mine.iter().filter(|r| r.solved).collect();
            let col = |f: &dyn Fn(&Trial) -> f64| {
                median_iqr(&ok.iter().map(|r| f(r)).collect::<Vec<_>>())
            };
            Summary {
                trials: mine.len(),
                solved: ok.len(),
                success_ci: wilson(ok.len(), mine.len()),
                contacts: mine.iter().filter(|r| r.contact).count(),
                approximate: mine
                    .iter()
                    .filter(|r| r.status == Status::Approximate)
                    .count(),
                time_s: col(&|r| r.time_s),
                length: col(&|r| r.length),
                min_clearance: col(&|r| r.min_clearance),
                smoothness: col(&|r| r.smoothness),
                exec_contacts: mine.iter().filter(|r| r.exec_contact).count(),
                first_command_s: median_iqr(
                    &mine.iter().map(|r| r.first_command_s).collect::<Vec<_>>(),
                ),
                exec_time_s: col(&|r| r.exec_time_s),
                exec_min_clearance: col(&|r| r.exec_min_clearance),
                max_u: col(&|r| r.max_u),
                effort: col(&|r| r.effort),
                jerk: col(&|r| r.jerk),
                exec_reached: mine.iter().filter(|r| r.exec_reached).count(),
                disturbances: mine.iter().map(|r| r.disturbances).sum(),
                recoveries: mine.iter().map(|r| r.recoveries).sum(),
                replans: mine.iter().map(|r| r.replans).sum(),
                replan_s: median_iqr(
                    &mine
                        .iter()
                        .filter(|r| r.replans > 0)
                        .map(|r| r.replan_s)
                        .collect::<Vec<_>>(),
                ),
                world: w,
                planner: p,
            }
        })
        .collect()
}

/// The rows as CSV, one header line.
pub fn csv(rows: &[Trial]) -> String {
    let mut s = String::from(
        "world,planner,trial,seed,status,solved,contact,time_s,length,min_clearance,smoothness,waypoints,iterations,end_gap,first_command_s,exec_reached,exec_contact,exec_time_s,exec_length,exec_min_clearance,exec_mean_clearance,max_u,effort,jerk,saturated_s,disturbances,recoveries,replans,replan_s\n",
    );
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{:.6e},{:.6},{:.6},{:.6},{},{},{:.3e},{:.6e},{},{},{:.4},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6e},{:.4},{},{},{},{:.6e}\n",
            r.world,
            r.planner,
            r.trial,
            r.seed,
            r.status.name(),
            r.solved,
            r.contact,
            r.time_s,
            r.length,
            r.min_clearance,
            r.smoothness,
            r.waypoints,
            r.iterations,
            r.end_gap,
            r.first_command_s,
            r.exec_reached,
            r.exec_contact,
            r.exec_time_s,
            r.exec_length,
            r.exec_min_clearance,
            r.exec_mean_clearance,
            r.max_u,
            r.effort,
            r.jerk,
            r.saturated_s,
            r.disturbances,
            r.recoveries,
            r.replans,
            r.replan_s
        ));
    }
    s
}

fn fmt3((m, a, b): (f64, f64, f64), scale: f64, digits: usize) -> String {
    if !m.is_finite() {
        return "–".into();
    }
    format!(
        "{:.d$} [{:.d$}, {:.d$}]",
        m * scale,
        a * scale,
        b * scale,
        d = digits
    )
}

fn fmt_sci((m, a, b): (f64, f64, f64)) -> String {
    if !m.is_finite() {
        return "–".into();
    }
    format!("{m:.2e} [{a:.2e}, {b:.2e}]")
}

/// The summary as Markdown tables, two per world (the plans, then their executions).
pub fn markdown(summaries: &[Summary]) -> String {
    let mut s = String::new();
    let mut worlds: Vec<&str> = Vec::new();
    for x in summaries {
        if !worlds.contains(&x.world.as_str()) {
            worlds.push(&x.world);
        }
    }
    for w in worlds {
        s.push_str(&format!("### {w}\n\n"));
        s.push_str("| planner | solved | 95 % CI | contacts | approximate | planning ms, median [IQR] | length | min clearance | smoothness |\n");
        s.push_str("| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
        for x in summaries.iter().filter(|x| x.world == w) {
            s.push_str(&format!(
                "| `{}` | {}/{} | {:.2}–{:.2} | {} | {} | {} | {} | {} | {} |\n",
                x.planner,
                x.solved,
                x.trials,
                x.success_ci.0,
                x.success_ci.1,
                x.contacts,
                x.approximate,
                fmt3(x.time_s, 1e3, 3),
                fmt3(x.length, 1.0, 2),
                fmt3(x.min_clearance, 1.0, 3),
                fmt3(x.smoothness, 1.0, 3),
            ));
        }
        s.push_str("\nExecuted on the same unit-mass plant with the same limits (medians [IQR] over solved trials; first command over all trials):\n\n");
        s.push_str("| planner | contacts | first command µs | execution s | min clearance | peak \\|u\\| | effort ∫\\|u\\|dt | jerk ∫\\|u̇\\|²dt |\n");
        s.push_str("| --- | --- | --- | --- | --- | --- | --- | --- |\n");
        for x in summaries.iter().filter(|x| x.world == w) {
            s.push_str(&format!(
                "| `{}` | {} | {} | {} | {} | {} | {} | {} |\n",
                x.planner,
                x.exec_contacts,
                fmt3(x.first_command_s, 1e6, 1),
                fmt3(x.exec_time_s, 1.0, 2),
                fmt3(x.exec_min_clearance, 1.0, 3),
                fmt3(x.max_u, 1.0, 2),
                fmt3(x.effort, 1.0, 2),
                fmt_sci(x.jerk),
            ));
        }
        let mine: Vec<&Summary> = summaries.iter().filter(|x| x.world == w).collect();
        if mine.iter().any(|x| x.disturbances > 0) {
            s.push_str(&disturbed_table(&mine));
        }
        s.push('\n');
    }
    s
}

/// The disturbed executions of one world's planners as a Markdown table.
fn disturbed_table(mine: &[&Summary]) -> String {
    let mut s = String::from(
        "\nDisturbed: seeded velocity kicks during execution, the same for every planner of a \
         trial; a kick is recovered from when the motion still reaches the goal without touching \
         a true shape after it; a path tracker thrown off its reference plans again from rest:\n\n\
         | planner | reached | kicks | recovered | replans | replanning ms per trial, median [IQR] |\n\
         | --- | --- | --- | --- | --- | --- |\n",
    );
    for x in mine {
        s.push_str(&format!(
            "| `{}` | {}/{} | {} | {} | {} | {} |\n",
            x.planner,
            x.exec_reached,
            x.trials,
            x.disturbances,
            x.recoveries,
            x.replans,
            fmt3(x.replan_s, 1e3, 3),
        ));
    }
    s
}

/// One sentence per world and planner that stalled (ended `approximate`) in some trials, as a
/// Markdown paragraph under `### Stalls`; empty when no planner stalled.
pub fn stall_notes(summaries: &[Summary]) -> String {
    let lines: Vec<String> = summaries
        .iter()
        .filter(|x| x.approximate > 0)
        .map(|x| {
            format!(
                "- In `{}`, `{}` stalled in {} of {} trials: its path ended short of the goal \
                 (status `approximate`).",
                x.world, x.planner, x.approximate, x.trials
            )
        })
        .collect();
    if lines.is_empty() {
        String::new()
    } else {
        format!("### Stalls\n\n{}\n", lines.join("\n"))
    }
}
