//! The arena's rows in OMPL's benchmark log format, the text that OMPL's
//! `ompl_benchmark_statistics.py` (in the `ompl` package on PyPI) reads into the SQLite
//! `benchmark.db` that Planner Arena (plannerarena.org) plots.
//!
//! A log holds exactly one experiment (the parser reads one preamble and one block per planner,
//! then stops), so the arena writes:
//!
//! - `ompl/<world>.log`: one experiment per world, named after the world — OMPL's own layout,
//!   one log per problem; `ompl_benchmark_statistics.py DIR/ompl/*.log` gives one experiment
//!   per world in one database;
//! - `ompl.log`: every world of the arena as one experiment (`natmo_arena`), with the world as
//!   an enum run property `world` (OMPL's run properties are BOOLEAN, INTEGER, REAL or ENUM,
//!   so an enum is how a name fits), for one file that carries everything.
//!
//! Feed one or the other to a database, not both: every run would count twice.
//!
//! Run properties use OMPL's names where OMPL has the quantity (`time`, `solved`, `status`,
//! `approximate solution`, `solution difference`, `solution length`, `solution clearance`,
//! `solution smoothness`, `solution segments`, `correct solution`, `iterations`) and natmo's
//! otherwise (`contact`, `trial`, `seed`, `waypoints`); see [`PROPERTIES`]. Like OMPL, the
//! solution properties are empty for a run without a path, and a NaN or infinite value is
//! written empty (the parser stores it as NULL).
//!
//! Planner configurations are keyed by name and settings (the common properties), so a
//! planner's settings must be the same in every world's log for it to be one configuration:
//! [`planner_configs`] keeps the parameters whose value is the same in every world and marks
//! the others (a navigation function's certified gains) `per_world`, their values listed in
//! the setup text.

use super::Trial;
use crate::planner::{Param, Status};

/// OMPL's planner status enum (`ompl::base::PlannerStatus::StatusType`), in its order. OMPL's
/// own `asString` prints "Unknown status" for the last two; their names are written here.
pub const OMPL_STATUS: [&str; 10] = [
    "Unknown status",
    "Invalid start",
    "Invalid goal",
    "Unrecognized goal type",
    "Timeout",
    "Approximate solution",
    "Exact solution",
    "Crash",
    "Abort",
    "Infeasible",
];

/// The index of a natmo status in [`OMPL_STATUS`].
pub fn ompl_status(s: Status) -> usize {
    match s {
        Status::InvalidStart => 1,
        Status::InvalidGoal => 2,
        Status::Timeout => 4,
        Status::Approximate => 5,
        Status::Exact => 6,
        Status::Infeasible => 9,
    }
}

/// A number as the log writes it: shortest round-trip form, empty when not finite.
fn real(x: f64) -> String {
    if x.is_finite() {
        format!("{x:e}")
    } else {
        String::new()
    }
}

fn boolean(b: bool) -> String {
    if b { "1" } else { "0" }.into()
}

/// One run property: its OMPL name and type, and its value in a row.
pub struct Property {
    /// Name and type as the log's property line writes them (`"time REAL"`).
    pub name: &'static str,
    /// The value (empty when there is none).
    pub value: fn(&Trial) -> String,
}

fn has_path(t: &Trial) -> bool {
    t.waypoints > 0
}

/// Every run property, in the order written.
pub const PROPERTIES: &[Property] = &[
    Property {
        name: "time REAL",
        value: |t| real(t.time_s),
    },
    Property {
        // natmo's `solved`: an exact plan whose path touches no true shape (OMPL's is an
        // exact solution; its path is checked separately as `correct solution`).
        name: "solved BOOLEAN",
        value: |t| boolean(t.solved),
    },
    Property {
        name: "status ENUM",
        value: |t| ompl_status(t.status).to_string(),
    },
    Property {
        name: "approximate solution BOOLEAN",
        value: |t| {
            if has_path(t) {
                boolean(t.status != Status::Exact)
            } else {
                String::new()
            }
        },
    },
    Property {
        // OMPL: the distance from the path's end to the goal.
        name: "solution difference REAL",
        value: |t| real(t.end_gap),
    },
    Property {
        name: "solution length REAL",
        value: |t| {
            if has_path(t) {
                real(t.length)
            } else {
                String::new()
            }
        },
    },
    Property {
        // The smallest clearance along the whole path (OMPL's is over its states).
        name: "solution clearance REAL",
        value: |t| real(t.min_clearance),
    },
    Property {
        name: "solution smoothness REAL",
        value: |t| {
            if has_path(t) {
                real(t.smoothness)
            } else {
                String::new()
            }
        },
    },
    Property {
        name: "solution segments INTEGER",
        value: |t| {
            if has_path(t) {
                (t.waypoints - 1).to_string()
            } else {
                String::new()
            }
        },
    },
    Property {
        // OMPL: the path passes a separate validity check; here, it touches no true shape.
        name: "correct solution BOOLEAN",
        value: |t| {
            if has_path(t) {
                boolean(!t.contact)
            } else {
                String::new()
            }
        },
    },
    Property {
        name: "iterations INTEGER",
        value: |t| t.iterations.to_string(),
    },
    Property {
        name: "contact BOOLEAN",
        value: |t| boolean(t.contact),
    },
    Property {
        name: "trial INTEGER",
        value: |t| t.trial.to_string(),
    },
    Property {
        name: "seed INTEGER",
        value: |t| t.seed.to_string(),
    },
    Property {
        name: "waypoints INTEGER",
        value: |t| t.waypoints.to_string(),
    },
];

/// A planner configuration: its name and its settings (OMPL's common properties).
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerConfig {
    /// The planner's name (`rrt_connect`).
    pub name: String,
    /// `(name, value)` pairs, sorted by name.
    pub settings: Vec<(String, String)>,
}

/// The planners' configurations over every world of an arena, from each planner's parameters
/// in each world (`(world, planner, params)`, planners in arena order): a parameter whose value
/// differs between worlds is written `per_world`, and those values are returned as setup lines.
pub fn planner_configs(
    params: &[(String, String, Vec<Param>)],
) -> (Vec<PlannerConfig>, Vec<String>) {
    let mut names: Vec<&str> = Vec::new();
    for (_, p, _) in params {
        if !names.contains(&p.as_str()) {
            names.push(p);
        }
    }
    let mut configs = Vec::new();
    let mut setup = Vec::new();
    for name in names {
        let mine: Vec<&(String, String, Vec<Param>)> =
            params.iter().filter(|(_, p, _)| p == name).collect();
        let mut keys: Vec<&str> = mine
            .iter()
            .flat_map(|(_, _, ps)| ps.iter().map(|q| q.name))
            .collect();
        keys.sort_unstable();
        keys.dedup();
        let mut settings = Vec::new();
        for k in keys {
            let values: Vec<Option<f64>> = mine
                .iter()
                .map(|(_, _, ps)| ps.iter().find(|q| q.name == k).map(|q| q.value))
                .collect();
            let same = values.windows(2).all(|w| w[0] == w[1]);
            match (same, values.first()) {
                (true, Some(Some(v))) => settings.push((k.to_string(), format!("{v}"))),
                _ => {
                    settings.push((k.to_string(), "per_world".to_string()));
                    for ((w, _, _), v) in mine.iter().zip(&values) {
                        if let Some(v) = v {
                            setup.push(format!("{name} {k} in {w}: {v}"));
                        }
                    }
                }
            }
        }
        configs.push(PlannerConfig {
            name: name.to_string(),
            settings,
        });
    }
    (configs, setup)
}

/// One experiment's preamble: everything but the runs.
#[derive(Clone, Debug)]
pub struct Experiment {
    /// The experiment's name (one word: the parser keeps the line's last token).
    pub name: String,
    /// `(name, type, value)` experiment properties (name one word; type INTEGER, REAL or
    /// STRING).
    pub properties: Vec<(String, String, String)>,
    /// The host (one word).
    pub host: String,
    /// When it started, `YYYY-MM-DD HH:MM:SS` (UTC).
    pub date: String,
    /// Free text on the setup (no line starts with `|>>>`).
    pub setup: String,
    /// Free text on the processor (none if empty).
    pub cpu: String,
    /// The arena's seed.
    pub seed: u64,
    /// Each plan's wall-time limit, s.
    pub time_limit_s: f64,
    /// Runs per planner.
    pub runs: usize,
    /// Wall time to collect the runs, s.
    pub total_time_s: f64,
}

/// One word: whitespace becomes `_` (names and hosts end up as a line's last token).
pub fn word(s: &str) -> String {
    let w: String = s
        .chars()
        .map(|c| if c.is_whitespace() { '_' } else { c })
        .collect();
    if w.is_empty() { "NO_NAME".into() } else { w }
}

/// The log of one experiment: `rows` grouped by the planners of `configs` (in that order;
/// a planner with no row is left out). With `worlds`, every row also carries its world as the
/// enum run property `world` (index into `worlds`).
pub fn render(
    e: &Experiment,
    configs: &[PlannerConfig],
    rows: &[Trial],
    worlds: Option<&[String]>,
) -> String {
    let mut s = String::new();
    let line = |s: &mut String, l: String| {
        s.push_str(&l);
        s.push('\n');
    };
    line(
        &mut s,
        format!("natmo version {}", env!("CARGO_PKG_VERSION")),
    );
    line(&mut s, format!("Experiment {}", word(&e.name)));
    line(
        &mut s,
        format!("{} experiment properties", e.properties.len()),
    );
    for (n, t, v) in &e.properties {
        line(&mut s, format!("{} {t} = {v}", word(n)));
    }
    line(&mut s, format!("Running on {}", word(&e.host)));
    line(&mut s, format!("Starting at {}", e.date));
    let block = |s: &mut String, text: &str| {
        s.push_str("<<<|\n");
        for l in text.lines() {
            // A line starting with the closing token would end the block early.
            if l.starts_with("|>>>") {
                s.push(' ');
            }
            s.push_str(l);
            s.push('\n');
        }
        s.push_str("|>>>\n");
    };
    block(&mut s, &e.setup);
    if !e.cpu.is_empty() {
        block(&mut s, &e.cpu);
    }
    line(&mut s, format!("{} is the random seed", e.seed));
    line(&mut s, format!("{} seconds per run", e.time_limit_s));
    // natmo limits no planner's memory; OMPL's field is required, 0 here.
    line(&mut s, "0 MB per run".into());
    line(&mut s, format!("{} runs per planner", e.runs));
    line(
        &mut s,
        format!("{} seconds spent to collect the data", e.total_time_s),
    );
    let nenum = if worlds.is_some() { 2 } else { 1 };
    line(
        &mut s,
        format!("{nenum} enum type{}", if nenum > 1 { "s" } else { "" }),
    );
    line(&mut s, format!("status|{}", OMPL_STATUS.join("|")));
    if let Some(ws) = worlds {
        let names: Vec<String> = ws.iter().map(|w| w.replace('|', "_")).collect();
        line(&mut s, format!("world|{}", names.join("|")));
    }
    let present: Vec<&PlannerConfig> = configs
        .iter()
        .filter(|c| rows.iter().any(|r| r.planner == c.name))
        .collect();
    line(&mut s, format!("{} planners", present.len()));
    for c in present {
        line(&mut s, word(&c.name));
        line(&mut s, format!("{} common properties", c.settings.len()));
        for (k, v) in &c.settings {
            line(&mut s, format!("{k} = {v}"));
        }
        let nprop = PROPERTIES.len() + usize::from(worlds.is_some());
        line(&mut s, format!("{nprop} properties for each run"));
        for p in PROPERTIES {
            line(&mut s, p.name.to_string());
        }
        if worlds.is_some() {
            line(&mut s, "world ENUM".into());
        }
        let mine: Vec<&Trial> = rows.iter().filter(|r| r.planner == c.name).collect();
        line(&mut s, format!("{} runs", mine.len()));
        for r in mine {
            for p in PROPERTIES {
                s.push_str(&(p.value)(r));
                s.push_str("; ");
            }
            if let Some(ws) = worlds {
                if let Some(i) = ws.iter().position(|w| *w == r.world) {
                    s.push_str(&i.to_string());
                }
                s.push_str("; ");
            }
            s.push('\n');
        }
        line(&mut s, ".".into());
    }
    s
}

/// The host's name (`/proc/sys/kernel/hostname`, `$HOSTNAME`, or `UNKNOWN`).
pub fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .map(|h| word(&h))
        .unwrap_or_else(|| "UNKNOWN".into())
}

/// The processor, from `/proc/cpuinfo` (its model name) and the logical CPU count.
pub fn cpu_info() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, m)| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown processor".into());
    let n = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{model}, {n} logical CPUs")
}

/// A Unix time as `YYYY-MM-DD HH:MM:SS` (UTC; the proleptic Gregorian calendar).
pub fn utc(unix_s: u64) -> String {
    let (days, rem) = (unix_s / 86_400, unix_s % 86_400);
    // Days since 1970-01-01 to a civil date (Howard Hinnant's days_from_civil, inverted).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_dates() {
        assert_eq!(utc(0), "1970-01-01 00:00:00");
        // 2000-02-29 12:34:56 UTC and 2026-12-16 08:48:13 UTC (from `date -d ... +%s`).
        assert_eq!(utc(951_827_696), "2000-02-29 12:34:56");
        assert_eq!(utc(1_797_410_893), "2026-12-16 08:48:13");
    }

    #[test]
    fn per_world_parameters() {
        let p = |name, value| Param {
            name,
            value,
            doc: "",
        };
        let params = vec![
            (
                "a".to_string(),
                "navfn".to_string(),
                vec![p("kp", 1.0), p("max_time_s", 300.0)],
            ),
            (
                "b".to_string(),
                "navfn".to_string(),
                vec![p("kp", 2.0), p("max_time_s", 300.0)],
            ),
        ];
        let (c, setup) = planner_configs(&params);
        assert_eq!(
            c[0].settings,
            vec![
                ("kp".to_string(), "per_world".to_string()),
                ("max_time_s".to_string(), "300".to_string())
            ]
        );
        assert_eq!(setup, vec!["navfn kp in a: 1", "navfn kp in b: 2"]);
    }
}
