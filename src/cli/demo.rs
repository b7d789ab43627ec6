//! `natmo demo`: the main job. Certifies the bundled worlds (or reads their certificates
//! from the cache), starts the service in process on loopback, runs the bundled client
//! simulators against it over Zenoh — point robots in a sphere world, a star world and a
//! 3-D world, the arms, the satellite — and prints one summary table.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use clap::Args;
use rayon::prelude::*;

use super::serve::{catalog_options, runtime};
use super::{CliError, TuneArgs};
use natmo::attitude::track::track;
use natmo::bus::{BusConfig, Mode, RemoteArm, RemoteAttitude, RemoteNav, Server};
use natmo::certify::cache::{CertCache, Source};
use natmo::linalg::{nan_max, nan_min};
use natmo::nav::kinematic::{KinematicNav, Task};
use natmo::service::Catalog;
use natmo::service::nav::{AnyService, WorldService};
use natmo::sim::arm::ArmSimOptions;
use natmo::sim::{PointFeedback, SimOptions};

/// Arguments of `natmo demo`.
#[derive(Args, Debug)]
pub struct DemoArgs {
    /// World files or folders of them (`*.toml`), in any mix (repeatable, or several after
    /// one flag).
    #[arg(long, num_args = 1.., value_name = "PATH", default_value = "worlds")]
    pub worlds: Vec<PathBuf>,
    /// Folder of robots (URDF arms with `.arm.toml` targets, satellite files).
    #[arg(long, default_value = "robots")]
    pub robots: PathBuf,
    /// Random starts per point-robot and satellite scenario.
    #[arg(long, default_value_t = 6)]
    pub starts: usize,
    /// Listen on this endpoint (default: a free loopback port).
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Option<String>,
    /// Tune every world afresh and write no certificate cache.
    #[arg(long)]
    pub no_cache: bool,
    /// Print the summary as JSON on stdout (the numbers of both tables) instead of the
    /// tables; progress stays on stderr.
    #[arg(long)]
    pub json: bool,
    /// Census and tuning settings.
    #[command(flatten)]
    pub tune: TuneArgs,
    /// Rerun output (default: save=natmo-demo.rrd; `off` for none).
    #[command(flatten)]
    pub rerun: super::RerunArgs,
}

type Rec = natmo::viz::rr::RecordingStream;

/// One row of the summary.
struct Row {
    scenario: String,
    runs: usize,
    reached: usize,
    /// Median time to the goal over the runs that reached, s.
    time_s: Option<f64>,
    /// Smallest clearance to the true obstacles (point robots), m.
    clearance: Option<f64>,
    /// Largest final error (distance, m; or angle, degrees, for the satellite).
    error: f64,
    error_unit: &'static str,
    queries: usize,
    p50_us: Option<f64>,
}

fn median(v: Vec<f64>) -> Option<f64> {
    (!v.is_empty()).then(|| natmo::stats::upper_median(v))
}

fn progress(total: usize) -> indicatif::ProgressBar {
    super::progress_bar(total, "{msg:<40} {bar:30} {pos}/{len} runs [{elapsed}]")
}

/// Point robots from random starts in a served world, the control from the service.
fn point_robot<const D: usize>(
    s: &WorldService<D>,
    endpoint: &str,
    starts: usize,
    pb: &indicatif::ProgressBar,
    rec: Option<&Rec>,
) -> Result<Row, CliError> {
    let w = &s.world;
    let client = super::serve::client(endpoint, None, 30.0)?
        .with_stats()
        .with_name(format!("demo-{}", w.name));
    let root = format!("{}/", w.name);
    if let Some(r) = rec {
        natmo::viz::rr::world::log_world(r, &root, w, &s.tuned, &Default::default());
    }
    let map = match &s.tuned.nav {
        natmo::nav::Nav::Star(st) => Some(&st.map),
        natmo::nav::Nav::Sphere(_) => None,
    };
    let size = natmo::certify::region(w).scale;
    let fb = RemoteNav {
        client: &client,
        world: w.name.clone(),
        kp: None,
        kd: None,
    };
    let region = natmo::certify::region(w);
    let mut free = |q: &[f64; D]| -> Result<bool, natmo::control::ControlError> {
        Ok(PointFeedback::<D>::feedback(&fb, q, &[0.0; D])?.is_some())
    };
    let pts = natmo::sim::random_starts_where(w, region.lo, region.hi, starts, 0, 1e-3, &mut free)
        .map_err(CliError::usage)?;
    let o = SimOptions {
        kp: s.tuned.kp,
        kd: s.tuned.kd,
        record: false,
        ..SimOptions::default()
    };
    let clearance = |q: &[f64; D]| w.clearance(q).0;
    let runs: Vec<natmo::sim::Run> = pts
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let r = match rec {
                Some(rr) => {
                    let mut l = natmo::viz::rr::run::RunLogger::new(
                        rr,
                        &root,
                        &i.to_string(),
                        o.kp,
                        map,
                        size,
                    );
                    let r = natmo::sim::simulate_observed(
                        &fb,
                        w.destination,
                        &clearance,
                        p,
                        &o,
                        &mut l,
                    );
                    l.finish();
                    r
                }
                None => natmo::sim::simulate_with(&fb, w.destination, &clearance, p, &o),
            };
            pb.inc(1);
            r
        })
        .collect();
    if let Some(f) = runs.iter().find_map(|r| r.failure.clone()) {
        return Err(CliError::usage(format!("demo: {}: {f}", w.name)));
    }
    let stats = client.stats();
    Ok(Row {
        scenario: format!(
            "point robot, {} {}-D {} world",
            w.name,
            D,
            if w.is_sphere_world() {
                "sphere"
            } else {
                "star"
            }
        ),
        runs: runs.len(),
        reached: runs.iter().filter(|r| r.reached && !r.collided).count(),
        time_s: median(
            runs.iter()
                .filter(|r| r.reached)
                .map(|r| r.time_s)
                .collect(),
        ),
        clearance: runs.iter().map(|r| r.min_clearance).reduce(nan_min),
        error: runs.iter().map(|r| r.final_distance).fold(0.0, nan_max),
        error_unit: "m",
        queries: stats.calls,
        p50_us: stats.quantile_us(0.5),
    })
}

/// An arm from its home configuration to its `.arm.toml` target, on its own dynamics here,
/// with the torques from the service.
fn arm(
    catalog: &Catalog,
    name: &str,
    endpoint: &str,
    rec: Option<&Rec>,
) -> Result<Option<Row>, CliError> {
    let Some(e) = catalog.arm(name) else {
        return Ok(None);
    };
    let Some(target) = e.config.target else {
        return Ok(None);
    };
    let client = super::serve::client(endpoint, None, 30.0)?
        .with_stats()
        .with_name(format!("demo-{name}"));
    let start = e.config.home.clone().unwrap_or_else(|| e.arm.home());
    let nav = KinematicNav::new(
        &e.arm,
        Task::Hooke {
            target: target.into(),
        },
    );
    let opts = ArmSimOptions::default();
    let ctl = RemoteArm {
        client: &client,
        robot: name.to_string(),
        target,
        gravity: opts.gravity,
        kp: None,
        kd: None,
    };
    let run = match rec {
        Some(r) => {
            let mut l =
                natmo::viz::rr::arm::ArmLogger::new(r, &format!("{name}/"), &e.arm, Some(target));
            let run =
                natmo::sim::arm::simulate_observed(&e.arm, &ctl, &nav, &start, &opts, None, &mut l);
            l.finish();
            run
        }
        None => natmo::sim::arm::simulate_with(&e.arm, &ctl, &nav, &start, &opts, None),
    };
    if let Some(f) = run.failure {
        return Err(CliError::usage(format!("demo: arm {name}: {f}")));
    }
    let stats = client.stats();
    Ok(Some(Row {
        scenario: format!("arm {name} ({} joints) to its target", e.arm.n()),
        runs: 1,
        reached: run.reached as usize,
        time_s: run.reached.then_some(run.time_s),
        clearance: None,
        error: run.error,
        error_unit: "m",
        queries: stats.calls,
        p50_us: stats.quantile_us(0.5),
    }))
}

/// A satellite tracking a sinusoidal reference from Haar-random attitudes.
fn satellite(
    catalog: &Catalog,
    name: &str,
    endpoint: &str,
    starts: usize,
    pb: &indicatif::ProgressBar,
    rec: Option<&Rec>,
) -> Result<Option<Row>, CliError> {
    let Some(sat) = catalog.satellite(name) else {
        return Ok(None);
    };
    let client = super::serve::client(endpoint, None, 30.0)?
        .with_stats()
        .with_name(format!("demo-{name}"));
    let fb = RemoteAttitude {
        client: &client,
        satellite: name.to_string(),
    };
    let s = natmo::control::Sinusoid::default();
    let reference = serde_json::json!({
        "kind": "sinusoid",
        "u": [s.u.x, s.u.y, s.u.z], "amp_u": s.amp_u, "freq_u": s.freq_u,
        "v": [s.v.x, s.v.y, s.v.z], "amp_v": s.amp_v, "freq_v": s.freq_v,
    });
    let duration = sat.census_horizon();
    let dt = natmo::attitude::RunOptions::for_satellite(&sat, duration, 0.0).dt;
    let tracks: Vec<natmo::attitude::track::Track> =
        natmo::attitude::census::starts(starts, 0, 0.5)
            .par_iter()
            .map(|st| {
                let t = track(&sat, &fb, Some(&reference), st, dt, duration);
                pb.inc(1);
                t
            })
            .collect();
    if let Some(f) = tracks.iter().find_map(|t| t.failure.clone()) {
        return Err(CliError::usage(format!("demo: satellite {name}: {f}")));
    }
    if let (Some(r), Some(first)) = (rec, tracks.first()) {
        natmo::viz::rr::satellite::log_track(r, &format!("{name}/"), first, &sat.inertia);
    }
    let tol = 1f64.to_radians();
    // Time to stay within 1° of the reference.
    let settle: Vec<Option<f64>> = tracks
        .iter()
        .map(|t| {
            let last_out = t.samples.iter().rposition(|s| s.error_angle >= tol);
            match last_out {
                None => Some(0.0),
                Some(i) if i + 1 < t.samples.len() => Some(t.samples[i].t),
                Some(_) => None,
            }
        })
        .collect();
    let stats = client.stats();
    Ok(Some(Row {
        scenario: format!("satellite {name} tracking a sinusoid"),
        runs: tracks.len(),
        reached: settle.iter().filter(|s| s.is_some()).count(),
        time_s: median(settle.iter().flatten().copied().collect()),
        clearance: None,
        error: tracks
            .iter()
            .filter_map(|t| t.samples.last().map(|s| s.error_angle.to_degrees()))
            .fold(0.0, nan_max),
        error_unit: "°",
        queries: stats.calls,
        p50_us: stats.quantile_us(0.5),
    }))
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("-".into(), |x| format!("{x:.digits$}"))
}

/// Run `natmo demo`.
pub fn run(a: DemoArgs) -> Result<ExitCode, CliError> {
    let t_start = Instant::now();
    let files = super::world_paths(&a.worlds, "--worlds")?;
    if !a.robots.is_dir() {
        return Err(CliError::usage(format!(
            "--robots {}: not a folder",
            a.robots.display()
        )));
    }
    if a.starts == 0 || a.starts > 1000 {
        return Err(CliError::usage(format!(
            "--starts {}: must be between 1 and 1000",
            a.starts
        )));
    }
    let cache = if a.no_cache {
        CertCache::new(None)
    } else {
        CertCache::new(CertCache::default_dir())
    };
    // The demo's service serves only the demo's own clients, which integrate their starts in
    // parallel (one client name per world): no rate limit, whatever the number of cores.
    let mut opts = catalog_options(&a.tune, cache, false)?;
    opts.rate_limit = 0.0;
    let catalog = Arc::new(Catalog::new(opts));
    if files.is_empty() {
        return Err(CliError::usage(format!(
            "--worlds {}: no world files (*.toml)",
            a.worlds
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(" ")
        )));
    }
    // The service's session first (its endpoint bound, nothing declared), so that a bad
    // --listen is refused before the worlds are certified.
    let endpoint = a
        .listen
        .clone()
        .unwrap_or_else(|| format!("tcp/127.0.0.1:{}", natmo::bus::free_port().unwrap_or(7447)));
    let cfg = BusConfig {
        mode: Some(Mode::Peer),
        listen: vec![endpoint.clone()],
        ..Default::default()
    }
    .zenoh(&[])
    .map_err(|e| CliError::usage(e.0))?;
    let rt = runtime()?;
    let session = rt
        .block_on(Server::open(cfg))
        .map_err(|e| CliError::usage(format!("demo: --listen {endpoint}: {}", e.0)))?;
    let pb = progress(files.len());
    pb.set_message("certifying the worlds");
    let report = catalog.load_files(&files, &a.robots, &|l| {
        if l.starts_with("world ") {
            pb.inc(1);
        }
    });
    pb.finish_and_clear();
    for s in &report.skipped {
        eprintln!("natmo demo: skipped: {s}");
    }

    // The worlds and their certificates (with --json, printed at the end with the rest).
    let mut world_rows = Vec::new();
    for (name, src) in &report.worlds {
        let Some(svc) = catalog.world(name) else {
            continue;
        };
        let r = svc.report();
        world_rows.push(serde_json::json!({
            "world": r.name,
            "dim": r.dim,
            "obstacles": r.obstacles.len(),
            "form": r.form.name(),
            "k": r.k,
            "lambda": r.lambda,
            "certified": r.certified,
            "critical_points": r.counts(),
            "from_cache": *src == Source::Cache,
            "tune_s": (*src != Source::Cache).then_some(r.elapsed_s),
        }));
    }
    if !a.json {
        println!(
            "{:<16} {:>3} {:>9} {:<17} {:>5} {:>8} {:>9} {:<16} {:>7}",
            "world",
            "dim",
            "obstacles",
            "form",
            "k",
            "lambda",
            "certified",
            "critical points",
            "tune s"
        );
        for (name, src) in &report.worlds {
            let Some(svc) = catalog.world(name) else {
                continue;
            };
            let r = svc.report();
            println!(
                "{:<16} {:>3} {:>9} {:<17} {:>5} {:>8} {:>9} {:<16} {:>7}",
                r.name,
                r.dim,
                r.obstacles.len(),
                r.form.name(),
                r.k,
                r.lambda.map(|l| format!("{l:.0e}")).unwrap_or("-".into()),
                if r.certified { "yes" } else { "NO" },
                format!("{:?}", r.counts()),
                if *src == Source::Cache {
                    "cache".to_string()
                } else {
                    format!("{:.1}", r.elapsed_s)
                }
            );
        }
        println!("(critical points by Morse index: [minima, saddles..., maxima])\n");
    }

    // The service, in process, on loopback.
    let point_worlds: Vec<&str> = ["me570", "star_boxes", "office", "spatial"]
        .into_iter()
        .filter(|w| catalog.world(w).is_some())
        .collect();
    let arms: Vec<&str> = ["rr", "planar3", "scara"]
        .into_iter()
        .filter(|r| catalog.arm(r).is_some())
        .collect();
    let default_rrd = PathBuf::from("natmo-demo.rrd");
    let bp = natmo::viz::rr::dashboards::demo(
        &point_worlds
            .iter()
            .filter_map(|w| {
                let svc = catalog.world(w)?;
                let r = svc.report();
                Some(natmo::viz::rr::dashboards::DemoWorld {
                    name: w.to_string(),
                    star: r.transform.is_some(),
                    dim: r.dim,
                })
            })
            .collect::<Vec<_>>(),
        &arms.iter().map(|a| a.to_string()).collect::<Vec<_>>(),
        "lee2010",
    )
    .blueprint();
    let rec = a.rerun.open_or(
        "demo",
        Some(natmo::viz::rr::Sink::Save(default_rrd.clone())),
        Some(bp),
    )?;
    let log = rec
        .clone()
        .map(|r| Arc::new(natmo::viz::rr::service::ServiceLog::start(r)));
    let observer = log
        .clone()
        .map(|l| l as Arc<dyn natmo::service::QueryObserver>);
    let server = rt
        .block_on(Server::start_on(catalog.clone(), session, false, observer))
        .map_err(|e| CliError::usage(format!("demo: {}", e.0)))?;
    note!("natmo demo: serving on {endpoint}; the clients below ask it over Zenoh");
    let total = point_worlds.len() * a.starts + arms.len() + a.starts;
    let pb = progress(total);
    let mut rows = Vec::new();
    let result = (|| -> Result<(), CliError> {
        for w in &point_worlds {
            pb.set_message(format!("point robot in {w}"));
            let svc = catalog.world(w).expect("filtered above");
            rows.push(match svc.as_ref() {
                AnyService::D2(s) => point_robot(s, &endpoint, a.starts, &pb, rec.as_ref())?,
                AnyService::D3(s) => point_robot(s, &endpoint, a.starts, &pb, rec.as_ref())?,
            });
        }
        for r in &arms {
            pb.set_message(format!("arm {r}"));
            if let Some(row) = arm(&catalog, r, &endpoint, rec.as_ref())? {
                rows.push(row);
            }
            pb.inc(1);
        }
        pb.set_message("satellite lee2010");
        if let Some(row) = satellite(&catalog, "lee2010", &endpoint, a.starts, &pb, rec.as_ref())? {
            rows.push(row);
        }
        Ok(())
    })();
    pb.finish_and_clear();
    let served = server.stats();
    let _ = rt.block_on(server.close());
    if let Some(l) = log {
        l.shutdown();
    }
    let saved = match (&a.rerun.rerun, &rec) {
        (None, Some(_)) => Some(default_rrd),
        (Some(super::SinkArg(Some(natmo::viz::rr::Sink::Save(p)))), _) => Some(p.clone()),
        _ => None,
    };
    super::close_recording(rec);
    result?;

    let ok = report.skipped.is_empty() && rows.iter().all(|r| r.reached == r.runs);
    let wall_s = t_start.elapsed().as_secs_f64();
    if a.json {
        let scenarios: Vec<serde_json::Value> = rows
            .iter()
            .map(|r| {
                serde_json::json!({
                    "scenario": r.scenario,
                    "runs": r.runs,
                    "reached": r.reached,
                    "median_time_s": r.time_s,
                    "min_clearance": r.clearance,
                    "final_error": r.error,
                    "error_unit": r.error_unit,
                    "queries": r.queries,
                    "p50_us": r.p50_us,
                })
            })
            .collect();
        let out = serde_json::json!({
            "worlds": world_rows,
            "skipped": report.skipped,
            "scenarios": scenarios,
            "queries_served": served.served,
            "queries_refused": served.failed,
            "wall_s": wall_s,
            "recording": saved,
            "ok": ok,
        });
        println!("{out}");
    } else {
        print_scenarios(
            &rows,
            served.served,
            served.failed,
            wall_s,
            saved.as_deref(),
        );
    }
    Ok(if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// The table of the scenarios, the queries served and where the recording went.
fn print_scenarios(
    rows: &[Row],
    served: u64,
    failed: u64,
    wall_s: f64,
    saved: Option<&std::path::Path>,
) {
    println!(
        "{:<40} {:>8} {:>10} {:>13} {:>12} {:>8} {:>9}",
        "scenario (client over Zenoh)",
        "reached",
        "t goal s",
        "min clear m",
        "final error",
        "queries",
        "p50 µs"
    );
    for r in rows {
        println!(
            "{:<40} {:>8} {:>10} {:>13} {:>12} {:>8} {:>9}",
            r.scenario,
            format!("{}/{}", r.reached, r.runs),
            opt(r.time_s, 2),
            opt(r.clearance, 4),
            format!("{:.2e} {}", r.error, r.error_unit),
            r.queries,
            opt(r.p50_us, 0)
        );
    }
    println!(
        "({} queries served in all, {} refused; point robots start at rest at random free points, reached = within 1 mm with no contact; arms within 1 mm; the satellite within 1° of its reference; wall {:.1} s)",
        served, failed, wall_s
    );
    if let Some(p) = saved {
        println!(
            "recording: {} — open it with `rerun {}` (the viewer: pip install rerun-sdk==0.36.3)",
            p.display(),
            p.display()
        );
    }
}
