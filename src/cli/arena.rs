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
    /// A suite of worlds: `bundled` (every world in worlds/).
    #[arg(long, value_name = "NAME")]
    pub suite: Option<String>,
    /// Planners, comma-separated (navfn, apf, rrt_connect, astar, prm).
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

fn one<const D: usize>(
    w: &World<D>,
    text: &str,
    a: &ArenaArgs,
    cache: &CertCache,
    o: &ArenaOptions,
) -> Result<Vec<Trial>, CliError> {
    let opts = a.tune.options(D)?;
    let sp = super::spinner(&format!("{}: certifying", w.name));
    let (t, _) = cache.tune(w, text, &opts, &mut |_| {});
    sp.finish_and_clear();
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
    Ok(rows)
}

/// Run `natmo arena`.
pub fn run(a: ArenaArgs) -> Result<ExitCode, CliError> {
    for p in &a.planners {
        if !NAMES.contains(&p.as_str()) {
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
    let mut files = a.worlds.clone();
    match a.suite.as_deref() {
        None => {}
        Some("bundled") => files.extend(super::world_files(std::path::Path::new("worlds"))?),
        Some(s) => {
            return Err(CliError::usage(format!(
                "--suite: unknown suite \"{s}\" (suites: bundled)"
            )));
        }
    }
    if files.is_empty() {
        return Err(CliError::usage(
            "no worlds: pass --worlds FILE... or --suite bundled",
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
    };
    let mut rows = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f)
            .map_err(|e| CliError::usage(format!("{}: {e}", f.display())))?;
        rows.extend(match super::load_world(f)? {
            AnyWorld::D2(w) => one(&w, &text, &a, &cache, &o)?,
            AnyWorld::D3(w) => one(&w, &text, &a, &cache, &o)?,
        });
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
    let report = format!(
        "# natmo arena\n\n`natmo arena` {} world(s), planners {}, {} trials each, seed {}, \
         {} s per plan. Every planner gets the same starts (at rest, random, free for the \
         navigation function too), the world's destination as its goal, and the same validity \
         checker (parry's distance to the true shapes). `solved` = an exact plan whose path \
         never touches a true shape; medians and interquartile ranges are over solved trials; \
         the interval is Wilson's 95 % score interval. Planning time for `navfn` is the time to \
         integrate its closed-loop motion (its function was certified beforehand).\n\n{tables}",
        files.len(),
        a.planners.join(", "),
        a.trials,
        a.seed,
        a.time_limit
    );
    write("report.md", &report)?;
    print!("{tables}");
    println!(
        "wrote {} and {}",
        a.out.join("report.md").display(),
        a.out.join("results.csv").display()
    );
    Ok(ExitCode::SUCCESS)
}
