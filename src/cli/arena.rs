//! `natmo arena`: the planners on the same problems, written as `report.md` and `results.csv`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::{CliError, TuneArgs};
use natmo::arena::{ArenaOptions, Trial, csv, markdown, run_world, summarise};
use natmo::certify::cache::CertCache;
use natmo::planner::{NAMES, Termination};
use natmo::world::{AnyWorld, World};

/// Arguments of `natmo arena`.
#[derive(Args, Debug)]
pub struct ArenaArgs {
    /// World files (repeatable, or several after one flag).
    #[arg(long, num_args = 1.., value_name = "FILE")]
    pub worlds: Vec<PathBuf>,
    /// A suite of worlds: `bundled` (every world in worlds/), `generated` (seeded random
    /// sphere and star worlds, written to OUT/worlds/), `traps` (suites/traps/: worlds where
    /// potential fields stall).
    #[arg(long, value_name = "NAME")]
    pub suite: Option<String>,
    /// Planners, comma-separated (navfn, apf, rrt_connect, astar, prm; `navfn:LAW` runs the
    /// navigation function under another law: natural, apriori, energy, speed).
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
    /// Output folder (report.md, results.csv).
    #[arg(long, default_value = "arena")]
    pub out: PathBuf,
    /// Tune every world afresh and write no certificate cache.
    #[arg(long)]
    pub no_cache: bool,
    /// Tuning settings.
    #[command(flatten)]
    pub tune: TuneArgs,
}

/// One world's trials; `None` when a suite world does not certify (skipped, with a note).
fn one<const D: usize>(
    w: &World<D>,
    text: &str,
    a: &ArenaArgs,
    cache: &CertCache,
    o: &ArenaOptions,
    skippable: bool,
) -> Result<Option<Vec<Trial>>, CliError> {
    let opts = a.tune.options(D)?;
    let sp = super::spinner(&format!("{}: certifying", w.name));
    let (t, _) = cache.tune(w, text, &opts, &mut |_| {});
    sp.finish_and_clear();
    if !t.certified && skippable {
        return Ok(None);
    }
    if !t.certified {
        return Err(CliError::usage(format!(
            "{}: the navigation function is not certified (natmo check {} says why)",
            w.path.display(),
            w.path.display()
        )));
    }
    let pb = indicatif::ProgressBar::new((o.trials * o.planners.len()) as u64);
    pb.set_draw_target(indicatif::ProgressDrawTarget::stderr());
    if let Ok(style) = indicatif::ProgressStyle::with_template(&format!(
        "arena {} {{bar:30}} {{pos}}/{{len}} plans [{{elapsed}}, eta {{eta}}]",
        w.name
    )) {
        pb.set_style(style);
    }
    let rows = run_world(w, &t, o, &mut || pb.inc(1)).map_err(CliError::usage)?;
    pb.finish_and_clear();
    Ok(Some(rows))
}

/// Run `natmo arena`.
pub fn run(a: ArenaArgs) -> Result<ExitCode, CliError> {
    for p in &a.planners {
        let base = p.split(':').next().unwrap_or(p);
        if p.starts_with("navfn:") {
            natmo::sim::limited::Law::parse(&p["navfn:".len()..])
                .map_err(|e| CliError::usage(format!("--planners {p}: {e}")))?;
        } else if !NAMES.contains(&base) || p.contains(':') {
            return Err(CliError::usage(format!(
                "--planners: unknown planner \"{p}\" (planners: {})",
                NAMES.join(", ")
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
    let mut files: Vec<(PathBuf, bool)> = a.worlds.iter().map(|f| (f.clone(), false)).collect();
    let mut generated = Vec::new();
    match a.suite.as_deref() {
        None => {}
        Some("bundled") => files.extend(
            super::world_files(std::path::Path::new("worlds"))?
                .into_iter()
                .map(|f| (f, true)),
        ),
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
                "--suite: unknown suite \"{s}\" (suites: bundled, generated, traps)"
            )));
        }
    }
    if files.is_empty() {
        return Err(CliError::usage(
            "no worlds: pass --worlds FILE... or --suite bundled|generated|traps",
        ));
    }
    let cache = if a.no_cache {
        CertCache::new(None)
    } else {
        CertCache::new(CertCache::default_dir())
    };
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
    };
    o.limits.check("--").map_err(|e| {
        CliError::usage(
            e.replace("--acceleration", "--a-max")
                .replace("--speed", "--v-max"),
        )
    })?;
    let mut rows = Vec::new();
    // Per world: its file and whether it certified (a suite world that does not is skipped).
    let mut census: Vec<(String, PathBuf, bool)> = Vec::new();
    for (f, skippable) in &files {
        let text = std::fs::read_to_string(f)
            .map_err(|e| CliError::usage(format!("{}: {e}", f.display())))?;
        let w = super::load_world(f)?;
        let got = match &w {
            AnyWorld::D2(w) => one(w, &text, &a, &cache, &o, *skippable)?,
            AnyWorld::D3(w) => one(w, &text, &a, &cache, &o, *skippable)?,
        };
        census.push((w.name().to_string(), f.clone(), got.is_some()));
        match got {
            Some(r) => rows.extend(r),
            None => eprintln!(
                "{}: skipped, the navigation function is not certified (natmo check {} says why)",
                f.display(),
                f.display()
            ),
        }
    }
    let summaries = summarise(&rows);
    std::fs::create_dir_all(&a.out)
        .map_err(|e| CliError::usage(format!("--out {}: {e}", a.out.display())))?;
    let write = |name: &str, text: &str| {
        let p = a.out.join(name);
        std::fs::write(&p, text).map_err(|e| CliError::usage(format!("{}: {e}", p.display())))
    };
    write("results.csv", &csv(&rows))?;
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
    if !generated.is_empty() {
        worlds.push_str(&format!(
            "\nThe generated worlds are written next to this report, in `{}`: `natmo check FILE` \
             or `natmo arena --worlds FILE` re-runs one.\n",
            a.out.join("worlds").display()
        ));
    }
    let report = format!(
        "# natmo arena\n\n`natmo arena` {} world(s), planners {}, {} trials each, seed {}, \
         {} s per plan. Every planner gets the same starts (at rest, random, free for the \
         navigation function too), the world's destination as its goal, and the same validity \
         checker (parry's distance to the true shapes). `solved` = an exact plan whose path \
         never touches a true shape; medians and interquartile ranges are over solved trials; \
         the interval is Wilson's 95 % score interval. Planning time for `navfn` is the time to \
         integrate its closed-loop motion (its function was certified beforehand).\n\n{worlds}\n\
         ## Results\n\n{tables}{stalls}",
        files.len(),
        a.planners.join(", "),
        a.trials,
        a.seed,
        a.time_limit
    );
    write("report.md", &report)?;
    print!("{tables}{stalls}");
    println!(
        "wrote {} and {}",
        a.out.join("report.md").display(),
        a.out.join("results.csv").display()
    );
    Ok(ExitCode::SUCCESS)
}
