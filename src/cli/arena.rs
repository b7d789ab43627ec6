//! `natmo arena`: the planners on the same problems, written as `report.md`, `results.csv`,
//! OMPL benchmark logs (`ompl.log`, `ompl/<world>.log`) and PNG plots.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use super::{CliError, TuneArgs};
use natmo::arena::{ArenaOptions, Trial, csv, markdown, ompl_log, plot, run_world, summarise};
use natmo::certify::cache::CertCache;
use natmo::planner::{Param, Termination, all_names, by_name};
use natmo::world::{AnyWorld, World};

/// Arguments of `natmo arena`.
#[derive(Args, Debug)]
pub struct ArenaArgs {
    /// World files or folders of them (`*.toml`, sorted), in any mix (repeatable, or
    /// several after one flag).
    #[arg(long, num_args = 1.., value_name = "PATH")]
    pub worlds: Vec<PathBuf>,
    /// A suite of worlds: `bundled` (every world in worlds/), `generated` (seeded random
    /// sphere and star worlds, written to OUT/worlds/), `traps` (suites/traps/: worlds where
    /// potential fields stall), `arms` (the C-space star worlds of the RR and 3-joint arms,
    /// in joint space).
    #[arg(long, value_name = "NAME")]
    pub suite: Option<String>,
    /// Planners, comma-separated (the help lists natmo's planners and laws: see
    /// [`planners_help`]).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "navfn,apf,rrt_connect,astar,prm"
    )]
    pub planners: Vec<String>,
    /// Trials (random starts at rest) per world.
    #[arg(long, default_value_t = 20)]
    pub trials: usize,
    /// Seed of the starts and of the planners.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Each planner's wall-time limit per trial, s.
    #[arg(long, default_value_t = 5.0)]
    pub time_limit: f64,
    /// Acceleration limit of every planner's execution, m/s² (default: the world's
    /// `[limits]`, else 0.1 × the workspace radius).
    #[arg(long, value_name = "M_PER_S2")]
    pub a_max: Option<f64>,
    /// Speed limit of every execution, m/s (default: the world's `[limits]`, else 0.1 × the
    /// workspace radius).
    #[arg(long, value_name = "M_PER_S")]
    pub v_max: Option<f64>,
    /// Spread the trials over every `natmo serve` alive on the bus at this endpoint (their
    /// liveliness tokens), one query per trial; the rows are those of the local run for the
    /// same seed. Every instance must serve the worlds under the same names, from the same
    /// files and tuning.
    #[arg(long, visible_alias = "remote", value_name = "ENDPOINT")]
    pub connect: Option<String>,
    /// Disturbed runs: N velocity kicks per execution, each of MAG × the speed limit (default
    /// MAG 0.5), in random directions at random times within the shortest possible time from
    /// start to goal; seeded, the same for every planner of a trial. A feedback law runs on; a
    /// path tracker thrown off its path by more than v_max²/(8 a_max) stops and replans.
    #[arg(long, value_name = "N[,MAG]")]
    pub disturb: Option<String>,
    /// Output folder (report.md, results.csv).
    #[arg(long, default_value = "arena")]
    pub out: PathBuf,
    /// Tune every world afresh and write no certificate cache.
    #[arg(long)]
    pub no_cache: bool,
    /// Print the summary as JSON on stdout (the numbers of the tables, per world and
    /// planner) instead of the tables; progress stays on stderr.
    #[arg(long)]
    pub json: bool,
    /// Tuning settings.
    #[command(flatten)]
    pub tune: TuneArgs,
    /// Rerun output: every world's shapes and goal and every trial's executed motion, one
    /// colour per planner (`arena/{world}/{planner}/trial_{i}`).
    #[command(flatten)]
    pub rerun: super::RerunArgs,
}

/// The help of `--planners`, from the planner list and the laws.
pub fn planners_help() -> String {
    format!(
        "Planners, comma-separated: {}; `navfn:LAW` runs the navigation function under \
         another law: {}",
        all_names().join(", "),
        natmo::control::limited::Law::ALL
            .map(natmo::control::limited::Law::name)
            .join(", ")
    )
}

/// One world's part of the arena: its rows and what the logs and plots need.
struct WorldRun {
    rows: Vec<Trial>,
    /// `(world, planner, parameters)` per planner.
    params: Vec<(String, String, Vec<Param>)>,
    outline: plot::Outline,
    dim: usize,
    obstacles: usize,
    /// Wall time of its plans, s.
    seconds: f64,
}

/// Where a world's arena goes besides the report: trials over the bus, trajectories to Rerun.
#[derive(Clone, Copy)]
struct Sinks<'a> {
    remote: Option<&'a natmo::bus::Client>,
    rec: Option<&'a natmo::viz::rr::RecordingStream>,
}

fn one<const D: usize>(
    w: &World<D>,
    text: &str,
    a: &ArenaArgs,
    cache: &CertCache,
    o: &ArenaOptions,
    skippable: bool,
    sinks: Sinks<'_>,
) -> Result<Option<WorldRun>, CliError> {
    let opts = a.tune.options(D)?;
    let sp = super::spinner(&format!("{}: certifying", w.name));
    let (t, _) = cache.tune(w, text, &opts, &mut |_| {});
    sp.finish_and_clear();
    if !t.certified() && skippable {
        return Ok(None);
    }
    if !t.certified() {
        return Err(CliError::usage(format!(
            "{}: the navigation function is not certified (natmo check {} says why)",
            w.path.display(),
            w.path.display()
        )));
    }
    let pb = super::progress_bar(
        o.trials * o.planners.len(),
        &format!(
            "arena {} {{bar:30}} {{pos}}/{{len}} plans [{{elapsed}}, eta {{eta}}]",
            w.name
        ),
    );
    let t0 = std::time::Instant::now();
    let rows = match sinks.remote {
        None => run_world(w, &t, o, &mut || pb.inc(1)).map_err(CliError::usage)?,
        Some(client) => {
            let starts = natmo::arena::starts(w, &t, o);
            let (rows, stats) = natmo::bus::arena::run_remote(
                client,
                &w.name,
                o,
                &starts,
                (t.kp, t.kd),
                &natmo::bus::arena::RemoteOptions::default(),
                &|n| pb.inc(n as u64),
            )
            .map_err(CliError::usage)?;
            let by: Vec<String> = stats
                .answered
                .iter()
                .map(|(i, n)| format!("{i}: {n}"))
                .collect();
            pb.suspend(|| {
                note!(
                    "{}: trials per instance {}; re-sent {}",
                    w.name,
                    by.join(", "),
                    stats.resent
                )
            });
            rows
        }
    };
    let seconds = t0.elapsed().as_secs_f64();
    pb.finish_and_clear();
    if let Some(rec) = sinks.rec {
        natmo::viz::rr::arena::log_world(rec, w, &rows, &o.planners);
    }
    let mut params = Vec::new();
    for n in &o.planners {
        let p = by_name::<D>(n, Some(&t)).map_err(CliError::usage)?;
        params.push((w.name.clone(), n.clone(), p.params()));
    }
    Ok(Some(WorldRun {
        rows,
        params,
        outline: plot::outline(w),
        dim: D,
        obstacles: w.obstacles.len(),
        seconds,
    }))
}

/// Run `natmo arena`.
pub fn run(a: ArenaArgs) -> Result<ExitCode, CliError> {
    let names = all_names();
    for p in &a.planners {
        let base = p.split(':').next().unwrap_or(p);
        if let Some(law) = p.strip_prefix("navfn:") {
            natmo::control::limited::Law::parse(law)
                .map_err(|e| CliError::usage(format!("--planners {p}: {e}")))?;
        } else if !names.iter().any(|n| n == base) || p.contains(':') {
            return Err(CliError::usage(format!(
                "--planners: unknown planner \"{p}\" (planners: {})",
                names.join(", ")
            )));
        }
    }
    if a.trials == 0 || a.trials > 100_000 {
        return Err(CliError::usage("--trials: between 1 and 100000"));
    }
    if !(a.time_limit.is_finite() && a.time_limit > 0.0) {
        return Err(CliError::usage("--time-limit: a number of seconds > 0"));
    }
    // (file, from a suite: skipped with a note when it does not certify)
    let mut files: Vec<(PathBuf, bool)> = super::world_paths(&a.worlds, "--worlds")?
        .into_iter()
        .map(|f| (f, false))
        .collect();
    let mut generated = Vec::new();
    let mut arms = false;
    match a.suite.as_deref() {
        None => {}
        Some("bundled") => files.extend(
            super::world_files(std::path::Path::new("worlds"))?
                .into_iter()
                .map(|f| (f, true)),
        ),
        Some("arms") => arms = true,
        Some("traps") => files.extend(
            super::world_files(std::path::Path::new(natmo::arena::suites::TRAPS_DIR))?
                .into_iter()
                .map(|f| (f, true)),
        ),
        Some("generated") => {
            let dir = a.out.join("worlds");
            std::fs::create_dir_all(&dir)
                .map_err(|e| CliError::usage(format!("--out {}: {e}", dir.display())))?;
            for (b, how) in natmo::arena::suites::generated().map_err(CliError::usage)? {
                let f = dir.join(format!("{}.toml", b.name()));
                b.write(
                    &f,
                    &format!("Generated by `natmo arena --suite generated`: {how}."),
                )
                .map_err(|e| CliError::usage(format!("{}: {e}", f.display())))?;
                generated.push(f.clone());
                files.push((f, true));
            }
        }
        Some(s) => {
            return Err(CliError::usage(format!(
                "--suite: unknown suite \"{s}\" (suites: arms, bundled, generated, traps)"
            )));
        }
    }
    if files.is_empty() && !arms {
        return Err(CliError::usage(
            "no worlds: pass --worlds PATH... or --suite arms|bundled|generated|traps",
        ));
    }
    let cache = if a.no_cache {
        CertCache::new(None)
    } else {
        CertCache::new(CertCache::default_dir())
    };
    let disturb = a
        .disturb
        .as_deref()
        .map(natmo::planner::disturb::Impulses::parse)
        .transpose()
        .map_err(|e| CliError::usage(format!("--disturb {e}")))?;
    let o = ArenaOptions {
        planners: a.planners.clone(),
        trials: a.trials,
        seed: a.seed,
        stop: Termination {
            time_s: a.time_limit,
            ..Default::default()
        },
        limits: natmo::world::Actuation {
            acceleration: a.a_max,
            speed: a.v_max,
        },
        disturb,
    };
    o.limits.check("--").map_err(|e| {
        CliError::usage(
            e.replace("--acceleration", "--a-max")
                .replace("--speed", "--v-max"),
        )
    })?;
    let client = match &a.connect {
        None => None,
        Some(ep) => Some(super::serve::client(ep, None, 30.0)?),
    };
    let rec = a.rerun.open("arena")?;
    let sinks = Sinks {
        remote: client.as_ref(),
        rec: rec.as_ref(),
    };
    let started = std::time::SystemTime::now();
    let mut runs = Vec::new();
    let mut ran: Vec<PathBuf> = Vec::new();
    // Per world: its file and whether it certified (a suite world that does not is skipped).
    let mut census: Vec<(String, PathBuf, bool)> = Vec::new();
    for (f, skippable) in &files {
        let text = std::fs::read_to_string(f)
            .map_err(|e| CliError::usage(format!("{}: {e}", f.display())))?;
        let w = super::load_world(f)?;
        let got = match &w {
            AnyWorld::D2(w) => one(w, &text, &a, &cache, &o, *skippable, sinks)?,
            AnyWorld::D3(w) => one(w, &text, &a, &cache, &o, *skippable, sinks)?,
        };
        census.push((w.name().to_string(), f.clone(), got.is_some()));
        match got {
            Some(r) => {
                runs.push(r);
                ran.push(f.clone());
            }
            None => eprintln!(
                "{}: skipped, the navigation function is not certified (natmo check {} says why)",
                f.display(),
                f.display()
            ),
        }
    }
    let mut arm_note = String::new();
    if arms {
        arm_note = arm_suite(&a, &cache, &o, sinks, &mut runs, &mut ran, &mut census)?;
    }
    if let Some(rec) = rec {
        let worlds: Vec<(String, usize)> = runs
            .iter()
            .map(|r| (r.outline.name.clone(), r.dim))
            .collect();
        let d = natmo::viz::rr::arena::dashboard(&worlds, &o.planners);
        if let Err(e) = d
            .blueprint()
            .send(&rec, rerun::blueprint::BlueprintActivation::default())
        {
            eprintln!("natmo: rerun: {e}");
        }
        super::close_recording(Some(rec));
    }
    let rows: Vec<Trial> = runs.iter().flat_map(|r| r.rows.iter().cloned()).collect();
    let summaries = summarise(&rows);
    std::fs::create_dir_all(&a.out)
        .map_err(|e| CliError::usage(format!("--out {}: {e}", a.out.display())))?;
    let write = |name: &str, text: &str| {
        let p = a.out.join(name);
        std::fs::write(&p, text).map_err(|e| CliError::usage(format!("{}: {e}", p.display())))
    };
    write("results.csv", &csv(&rows))?;
    write_ompl_logs(&a, &ran, &runs, started)?;
    let figures = write_plots(&a, &rows, &runs)?;
    let tables = markdown(&summaries);
    let stalls = natmo::arena::stall_notes(&summaries);
    let mut worlds =
        String::from("## Worlds\n\n| world | file | certified |\n| --- | --- | --- |\n");
    for (name, f, ok) in &census {
        worlds.push_str(&format!(
            "| {name} | `{}` | {} |\n",
            f.display(),
            if *ok { "yes" } else { "no: skipped" }
        ));
    }
    worlds.push_str(&arm_note);
    if !generated.is_empty() {
        worlds.push_str(&format!(
            "\nThe generated worlds are written next to this report, in `{}`: `natmo check FILE` \
             or `natmo arena --worlds FILE` re-runs one.\n",
            a.out.join("worlds").display()
        ));
    }
    let kicks = match &o.disturb {
        None => String::new(),
        Some(d) => format!(
            " Disturbed (`--disturb {},{}`): every execution is kicked {} time(s), each kick adding \
             {} × v_max to the velocity in a random direction at a random time within the \
             shortest possible time from start to goal, the same kicks for every planner of a \
             trial; a path tracker whose error exceeds v_max²/(8 a_max) brakes to rest and plans \
             again with its planner.",
            d.count, d.magnitude, d.count, d.magnitude
        ),
    };
    let report = format!(
        "# natmo arena\n\n`natmo arena` {} world(s), planners {}, {} trials each, seed {}, \
         {} s per plan. Every planner gets the same starts (at rest, random, free for the \
         navigation function too), the world's destination as its goal, and the same validity \
         checker (parry's distance to the true shapes). `solved` = an exact plan whose path \
         never touches a true shape; medians and interquartile ranges are over solved trials; \
         the interval is Wilson's 95 % score interval. Planning time for `navfn` is the time to \
         integrate its closed-loop motion (its function was certified beforehand).{kicks}\n\n{worlds}\n\
         ## Results\n\n{tables}{stalls}{figures}## OMPL benchmark logs\n\n`ompl/<world>.log` holds one OMPL experiment per \
         world and `ompl.log` the whole arena as one experiment (the world as the run property \
         `world`); either goes through `ompl_benchmark_statistics.py` into the `benchmark.db` \
         that Planner Arena (plannerarena.org) plots — one or the other, not both, or every run \
         counts twice.\n",
        census.len(),
        a.planners.join(", "),
        a.trials,
        a.seed,
        a.time_limit
    );
    write("report.md", &report)?;
    if a.json {
        let worlds: Vec<serde_json::Value> = census
            .iter()
            .map(|(name, f, ok)| json!({"name": name, "file": f, "certified": ok}))
            .collect();
        let out = json!({
            "worlds": worlds,
            "planners": a.planners,
            "trials": a.trials,
            "seed": a.seed,
            "time_limit_s": a.time_limit,
            "summaries": summaries,
            "files": {
                "report": a.out.join("report.md"),
                "results": a.out.join("results.csv"),
                "ompl": a.out.join("ompl.log"),
            },
        });
        println!("{out}");
    } else {
        print!("{tables}{stalls}");
        println!(
            "wrote {}, {}, {} and the plots",
            a.out.join("report.md").display(),
            a.out.join("results.csv").display(),
            a.out.join("ompl.log").display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// The `arms` suite: build each arm's C-space world, certify it (through the cache) and run
/// the planners on it, as [`one`] does for a file; a world that cannot be built or does not
/// certify is skipped with a note. Returns the report's paragraph on the arm worlds.
fn arm_suite(
    a: &ArenaArgs,
    cache: &CertCache,
    o: &ArenaOptions,
    sinks: Sinks<'_>,
    runs: &mut Vec<WorldRun>,
    ran: &mut Vec<PathBuf>,
    census: &mut Vec<(String, PathBuf, bool)>,
) -> Result<String, CliError> {
    use natmo::arena::suites::{ARMS, arm_world};
    let root = std::path::Path::new(".");
    let mut lines = Vec::new();
    if sinks.remote.is_some() {
        note!(
            "arena: the arms suite runs in this process (its C-space worlds are built here, no \
             service serves them)"
        );
    }
    let sinks = Sinks {
        remote: None,
        ..sinks
    };
    for p in &ARMS {
        let sp = super::spinner(&format!("{}: building its C-space world", p.urdf));
        let t0 = std::time::Instant::now();
        let got = match p.goal.len() {
            2 => arm_world::<2>(root, p).map(|w| {
                let s = (w.source.clone(), w.lipschitz, t0.elapsed().as_secs_f64());
                sp.finish_and_clear();
                (
                    w.world.name.clone(),
                    s,
                    one(&w.world, &w.key, a, cache, o, true, sinks),
                )
            }),
            _ => arm_world::<3>(root, p).map(|w| {
                let s = (w.source.clone(), w.lipschitz, t0.elapsed().as_secs_f64());
                sp.finish_and_clear();
                (
                    w.world.name.clone(),
                    s,
                    one(&w.world, &w.key, a, cache, o, true, sinks),
                )
            }),
        };
        sp.finish_and_clear();
        match got {
            Err(e) => {
                eprintln!("{}: skipped, no C-space star world: {e}", p.urdf);
                census.push((p.urdf.to_string(), PathBuf::from(p.urdf), false));
                lines.push(format!("- `{}`: no C-space star world ({e}).", p.urdf));
            }
            Ok((name, (source, lip, build_s), r)) => {
                let r = r?;
                census.push((name.clone(), PathBuf::from(p.urdf), r.is_some()));
                lines.push(format!(
                    "- `{name}`: {source}; built in {build_s:.2} s, L = {lip:.3} m/rad."
                ));
                match r {
                    Some(r) => {
                        runs.push(r);
                        ran.push(PathBuf::from(p.urdf));
                    }
                    None => eprintln!(
                        "{name}: skipped, the navigation function is not certified \
                         (natmo cspace {} --obstacles {} says why)",
                        p.urdf, p.obstacles
                    ),
                }
            }
        }
    }
    Ok(format!(
        "\nThe arm worlds are `natmo cspace`'s C-space star worlds, in joint space (rad): the \
         workspace is the ball inscribed in the joint limits, the obstacles the star \
         C-obstacles, and a C-obstacle's true shape is the arm's parry distance to what it \
         touches (the true link shapes) divided by `L`, the bound on how fast that distance \
         changes with the joints, so a clearance `c` means no contact within `c` rad. The \
         plant is the unit mass in joint space under the same limits (rad/s², rad/s):\n\n{}\n",
        lines.join("\n")
    ))
}

fn write_file(path: &std::path::Path, bytes: &[u8]) -> Result<(), CliError> {
    std::fs::write(path, bytes).map_err(|e| CliError::usage(format!("{}: {e}", path.display())))
}

/// A world's name as a file name.
fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// `ompl.log` (every world, one experiment) and `ompl/<world>.log` (one experiment each).
fn write_ompl_logs(
    a: &ArenaArgs,
    files: &[PathBuf],
    runs: &[WorldRun],
    started: std::time::SystemTime,
) -> Result<(), CliError> {
    let params: Vec<(String, String, Vec<Param>)> =
        runs.iter().flat_map(|r| r.params.iter().cloned()).collect();
    let (configs, per_world) = ompl_log::planner_configs(&params);
    let unix = started
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let mut setup = format!(
        "natmo {} arena: planners {}; {} trials per world; seed {}; {} s per plan.\n\
         Every planner gets the same starts (at rest, random, free for the navigation function \
         too), the world's destination as its goal and the same validity checker (parry's \
         distance to the true shapes). solved = an exact plan whose path touches no true shape.\n\
         No memory limit (0 MB in the log). Dates are UTC.\nWorlds:\n",
        env!("CARGO_PKG_VERSION"),
        a.planners.join(", "),
        a.trials,
        a.seed,
        a.time_limit
    );
    for (f, r) in files.iter().zip(runs) {
        setup.push_str(&format!(
            "  {} ({}, {}-D, {} obstacles)\n",
            r.outline.name,
            f.display(),
            r.dim,
            r.obstacles
        ));
    }
    if !per_world.is_empty() {
        setup.push_str("Parameters that differ between worlds (per_world in the settings):\n");
        for l in &per_world {
            setup.push_str(&format!("  {l}\n"));
        }
    }
    let cpu = ompl_log::cpu_info();
    let host = ompl_log::hostname();
    let worlds: Vec<String> = runs.iter().map(|r| r.outline.name.clone()).collect();
    let rows: Vec<Trial> = runs.iter().flat_map(|r| r.rows.iter().cloned()).collect();
    let all = ompl_log::Experiment {
        name: "natmo_arena".into(),
        properties: vec![("worlds".into(), "INTEGER".into(), worlds.len().to_string())],
        host: host.clone(),
        date: ompl_log::utc(unix),
        setup: setup.clone(),
        cpu: cpu.clone(),
        seed: a.seed,
        time_limit_s: a.time_limit,
        runs: a.trials * worlds.len(),
        total_time_s: runs.iter().map(|r| r.seconds).sum(),
    };
    write_file(
        &a.out.join("ompl.log"),
        ompl_log::render(&all, &configs, &rows, Some(&worlds)).as_bytes(),
    )?;
    let dir = a.out.join("ompl");
    std::fs::create_dir_all(&dir)
        .map_err(|e| CliError::usage(format!("{}: {e}", dir.display())))?;
    for r in runs {
        let e = ompl_log::Experiment {
            name: r.outline.name.clone(),
            properties: vec![
                ("dimension".into(), "INTEGER".into(), r.dim.to_string()),
                (
                    "obstacles".into(),
                    "INTEGER".into(),
                    r.obstacles.to_string(),
                ),
            ],
            runs: a.trials,
            total_time_s: r.seconds,
            ..all.clone()
        };
        write_file(
            &dir.join(format!("{}.log", file_stem(&r.outline.name))),
            ompl_log::render(&e, &configs, &r.rows, None).as_bytes(),
        )?;
    }
    Ok(())
}

/// `success.png`, `time.png` and `map-<world>.png`; returns the report's section on them.
fn write_plots(a: &ArenaArgs, rows: &[Trial], runs: &[WorldRun]) -> Result<String, CliError> {
    let png = |r: Result<Vec<u8>, String>| r.map_err(CliError::usage);
    write_file(&a.out.join("success.png"), &png(plot::success_png(rows))?)?;
    write_file(&a.out.join("time.png"), &png(plot::time_png(rows))?)?;
    let mut s = String::from(
        "## Plots\n\n![success rate per planner and world](success.png)\n\n\
         **Success.** One bar per planner and world: the fraction of trials solved (an exact \
         plan touching no true shape); the black error bar is Wilson's 95 % interval, so two \
         planners whose intervals overlap are not told apart by this many trials.\n\n\
         ![planning time per planner and world](time.png)\n\n\
         **Planning time.** One panel per world, one box per planner, over its solved trials, \
         on a logarithmic axis shared by the panels: the box spans the quartiles, the black \
         bar is the median, the whiskers reach the most extreme times within 1.5 \
         interquartile ranges and circles are the times beyond them; \"0 solved\" marks a \
         planner with no solved trial there.\n\n",
    );
    s.push_str(
        "**Maps.** Each world with every trial's path, one colour per planner: white is free \
         space, grey the obstacles' true shapes; black dots are the starts, the ringed dot the \
         goal. A solid line is a solved trial, a dashed line ending in a cross one that was \
         not (stalled, timed out, or touching an obstacle). A 3-D world is seen from above: \
         its paths projected on x–y, each obstacle cut through its centre.\n\n",
    );
    for r in runs {
        let name = format!("map-{}.png", file_stem(&r.outline.name));
        write_file(
            &a.out.join(&name),
            &png(plot::map_png(&r.outline, &r.rows))?,
        )?;
        s.push_str(&format!(
            "![{} with every path]({name})\n\n",
            r.outline.name
        ));
    }
    Ok(s)
}
