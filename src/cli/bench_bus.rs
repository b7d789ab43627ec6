//! `natmo bench bus`: the service's round trip, throughput, batch latency, memory and start-up,
//! each side by side in the same run with a raw Zenoh echo queryable in the same server
//! process (`natmo serve --echo`), so that the figures are ratios to what Zenoh itself costs
//! on this machine at this moment.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use clap::Args;
use serde_json::{Value, json};

use super::CliError;
use natmo::bus::{Client, ClientError};
use natmo::service::nav::NavRequest;

/// Arguments of `natmo bench bus`.
#[derive(Args, Debug)]
pub struct BusBenchArgs {
    /// Round trips per series (nav and echo, interleaved).
    #[arg(long, default_value_t = 4000)]
    pub queries: usize,
    /// Seconds per throughput series.
    #[arg(long, visible_alias = "seconds", default_value_t = 3.0)]
    pub duration: f64,
    /// Concurrent clients of the throughput series.
    #[arg(long, default_value_t = 8)]
    pub clients: usize,
    /// Also measure the Python client against the raw echo (needs this interpreter with
    /// eclipse-zenoh, e.g. .venv/bin/python).
    #[arg(long, value_name = "PYTHON")]
    pub python: Option<PathBuf>,
    /// World files or folders of them served (as `natmo serve --worlds`).
    #[arg(long, num_args = 1.., value_name = "PATH", default_value = "worlds")]
    pub worlds: Vec<PathBuf>,
    /// Folder of robots served.
    #[arg(long, default_value = "robots")]
    pub robots: PathBuf,
    /// Print JSON only.
    #[arg(long)]
    pub json: bool,
}

/// A `natmo serve` child, killed on drop.
pub(super) struct Serve {
    pub(super) child: Child,
    pub(super) endpoint: String,
    pub(super) startup_s: f64,
}

impl Drop for Serve {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Stop a serve with SIGTERM (it flushes its Rerun recording), killing it after 30 s.
pub(super) fn stop(mut s: Serve) {
    let _ = Command::new("kill")
        .args(["-TERM", &s.child.id().to_string()])
        .status();
    let t0 = Instant::now();
    while matches!(s.child.try_wait(), Ok(None)) && t0.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(20));
    }
}

pub(super) fn spawn_serve(
    worlds: &[PathBuf],
    robots: &Path,
    cache: &Path,
    extra: &[&str],
) -> Result<Serve, CliError> {
    let port =
        natmo::bus::free_port().map_err(|e| CliError::usage(format!("no free port: {e}")))?;
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let exe = std::env::current_exe().map_err(|e| CliError::usage(e.to_string()))?;
    let t0 = Instant::now();
    let mut child = Command::new(exe)
        .args([
            "serve",
            "--echo",
            "--rate-limit",
            "0",
            "--listen",
            &endpoint,
            "--cache",
        ])
        .arg(cache)
        .arg("--worlds")
        .args(worlds)
        .arg("--robots")
        .arg(robots)
        .args(extra)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .map_err(|e| CliError::usage(format!("cannot start natmo serve: {e}")))?;
    let err = child.stderr.take().expect("piped");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(err).lines().map_while(Result::ok) {
            if line.starts_with("natmo: serving on") {
                let _ = tx.send(());
            }
        }
    });
    let mut serve = Serve {
        child,
        endpoint,
        startup_s: 0.0,
    };
    rx.recv_timeout(Duration::from_secs(300))
        .map_err(|_| CliError::usage("natmo serve did not start within 300 s"))?;
    serve.startup_s = t0.elapsed().as_secs_f64();
    Ok(serve)
}

pub(super) fn rss_mb(pid: u32) -> Option<f64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let kb: f64 = s
        .lines()
        .find(|l| l.starts_with("VmRSS:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()?;
    Some(kb / 1024.0)
}

/// The value at rank `round((n - 1) p)` of sorted values (NaN when there are none).
pub(super) use natmo::stats::quantile_nearest as quantile;

fn quantiles(v: &mut [f64]) -> Value {
    v.sort_by(f64::total_cmp);
    let q = |p: f64| quantile(v, p);
    json!({"n": v.len(), "p50_us": q(0.5), "p90_us": q(0.9), "p99_us": q(0.99)})
}

fn call(c: &Client, key: &str, body: &[u8]) -> Result<f64, CliError> {
    let t0 = Instant::now();
    c.request(key, body)
        .map_err(|e: ClientError| CliError::usage(format!("{key}: {e}")))?;
    Ok(t0.elapsed().as_secs_f64() * 1e6)
}

/// Queries per second of `clients` concurrent sessions on `key` for `secs`.
fn throughput(
    endpoint: &str,
    clients: usize,
    secs: f64,
    key: &str,
    body: &[u8],
) -> Result<f64, CliError> {
    let sessions: Vec<Client> = (0..clients)
        .map(|_| super::serve::client(endpoint, None, 10.0))
        .collect::<Result<_, _>>()?;
    let deadline = Instant::now() + Duration::from_secs_f64(secs);
    let t0 = Instant::now();
    let counts: Vec<Result<usize, CliError>> = std::thread::scope(|s| {
        let hs: Vec<_> = sessions
            .iter()
            .map(|c| {
                s.spawn(move || -> Result<usize, CliError> {
                    let mut n = 0;
                    while Instant::now() < deadline {
                        c.request(key, body)
                            .map_err(|e| CliError::usage(format!("{key}: {e}")))?;
                        n += 1;
                    }
                    Ok(n)
                })
            })
            .collect();
        hs.into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(CliError::usage("a client thread panicked")))
            })
            .collect()
    });
    let n: usize = counts
        .into_iter()
        .collect::<Result<Vec<_>, _>>()?
        .iter()
        .sum();
    for c in sessions {
        let _ = c.close();
    }
    Ok(n as f64 / t0.elapsed().as_secs_f64())
}

const PYTHON_BENCH: &str = r#"
import json, sys, time, zenoh
endpoint, n = sys.argv[1], int(sys.argv[2])
conf = zenoh.Config.from_json5(json.dumps({"mode": "client", "connect": {"endpoints": [endpoint]},
    "scouting": {"multicast": {"enabled": False}}}))
nav = json.dumps({"q": [-7.0, 1.0], "dq": [0.1, 0.0]}).encode()
with zenoh.open(conf) as s:
    qn = s.declare_querier("natmo/nav/me570", timeout=10.0)
    probe = [r.ok.payload.to_bytes() for r in qn.get(payload=nav) if r.ok][0]
    echo_body = nav + b" " * max(0, len(probe) - len(nav))
    qe = s.declare_querier("natmo/bench/echo", timeout=10.0)
    out = {"nav": [], "echo": []}
    for i in range(n):
        for name, q, body in (("nav", qn, nav), ("echo", qe, echo_body)):
            t0 = time.perf_counter()
            got = [r.ok.payload.to_bytes() for r in q.get(payload=body) if r.ok]
            out[name].append((time.perf_counter() - t0) * 1e6)
            assert got, name
    print(json.dumps(out))
"#;

/// Run `natmo bench bus`.
pub fn run(a: BusBenchArgs) -> Result<std::process::ExitCode, CliError> {
    if a.queries == 0 || a.clients == 0 || !(a.duration > 0.0 && a.duration.is_finite()) {
        return Err(CliError::usage(
            "--queries, --clients: at least 1; --duration: a number > 0",
        ));
    }
    let cache = std::env::temp_dir().join(format!("natmo-bench-cache-{}", std::process::id()));
    let say = |m: &str| {
        if !a.json {
            note!("natmo bench bus: {m}");
        }
    };
    // Start-up: cold (tunes and fills the cache), then warm (reads it).
    say("starting natmo serve (cold cache)");
    let cold = spawn_serve(&a.worlds, &a.robots, &cache, &[])?;
    let cold_s = cold.startup_s;
    drop(cold);
    say("starting natmo serve (warm cache)");
    let serve = spawn_serve(&a.worlds, &a.robots, &cache, &[])?;
    let rss_start = rss_mb(serve.child.id());
    // The same clients name themselves, so that the logging service draws their tracks.
    let c = super::serve::client(&serve.endpoint, None, 10.0)?.with_name("bench");
    // A second service that records everything to Rerun as it serves.
    say("starting natmo serve --rerun save=... (warm cache)");
    let rrd = std::env::temp_dir().join(format!("natmo-bench-{}.rrd", std::process::id()));
    let save = format!("save={}", rrd.display());
    let logged = spawn_serve(&a.worlds, &a.robots, &cache, &["--rerun", &save])?;
    let cl = super::serve::client(&logged.endpoint, None, 10.0)?.with_name("bench");

    // Payloads: the echo carries as many bytes each way as a nav round trip's reply.
    let nav_body = serde_json::to_vec(&NavRequest {
        q: vec![-7.0, 1.0],
        dq: Some(vec![0.1, 0.0]),
        ..Default::default()
    })
    .map_err(|e| CliError::usage(e.to_string()))?;
    let reply_len = c
        .request("natmo/nav/me570", &nav_body)
        .map_err(|e| CliError::usage(format!("natmo/nav/me570: {e}")))?
        .len();
    let mut echo_body = nav_body.clone();
    echo_body.resize(reply_len.max(nav_body.len()), b' ');
    // A client moving on a small circle, so that the logged service's track grows.
    let moving: Vec<Vec<u8>> = (0..256)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 256.0;
            serde_json::to_vec(&NavRequest {
                q: vec![-7.0 + 0.05 * a.cos(), 1.0 + 0.05 * a.sin()],
                dq: Some(vec![0.1, 0.0]),
                ..Default::default()
            })
            .unwrap_or_default()
        })
        .collect();

    // Round trips, interleaved so that every series sees the same machine.
    say("round trips");
    for k in 0..200 {
        call(&c, "natmo/nav/me570", &moving[k % 256])?;
        call(&c, "natmo/bench/echo", &echo_body)?;
        call(&cl, "natmo/nav/me570", &moving[k % 256])?;
    }
    let (mut nav, mut echo, mut nav_logged) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..a.queries {
        nav.push(call(&c, "natmo/nav/me570", &moving[k % 256])?);
        echo.push(call(&c, "natmo/bench/echo", &echo_body)?);
        nav_logged.push(call(&cl, "natmo/nav/me570", &moving[k % 256])?);
    }
    let nav_q = quantiles(&mut nav);
    let echo_q = quantiles(&mut echo);
    let logged_q = quantiles(&mut nav_logged);

    // Throughput, each series in turn, twice, keeping the better of each.
    say("throughput");
    let mut tn: f64 = 0.0;
    let mut te: f64 = 0.0;
    for _ in 0..2 {
        tn = tn.max(throughput(
            &serve.endpoint,
            a.clients,
            a.duration,
            "natmo/nav/me570",
            &nav_body,
        )?);
        te = te.max(throughput(
            &serve.endpoint,
            a.clients,
            a.duration,
            "natmo/bench/echo",
            &echo_body,
        )?);
    }

    // A batch of 1000 nav requests at free points of the 70-circle world (its obstacles are
    // balls: the report's centres and radii say which points are free).
    say("batches");
    let world = c
        .world("ompl_circles")
        .map_err(|e| CliError::usage(format!("natmo/world/ompl_circles: {e}")))?;
    let (c0, r0) = (world.workspace.center.clone(), world.workspace.rho);
    let free = |p: &[f64; 2]| {
        let d = |c: &[f64]| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt();
        d(&c0) < 0.98 * r0 && world.obstacles.iter().all(|o| d(&o.center) > 1.02 * o.rho)
    };
    let mut points = Vec::new();
    let mut i = 0u64;
    while points.len() < 1000 && i < 1_000_000 {
        // A low-discrepancy sequence over the workspace's bounding square.
        let (u, v) = (
            (i as f64 * 0.754_877_666).fract(),
            (i as f64 * 0.569_840_290).fract(),
        );
        let p = [c0[0] + r0 * (2.0 * u - 1.0), c0[1] + r0 * (2.0 * v - 1.0)];
        if free(&p) {
            points.push(p);
        }
        i += 1;
    }
    let batch = json!({"batch": points.iter().map(|p| json!({"q": p})).collect::<Vec<_>>()});
    let batch_body = serde_json::to_vec(&batch).map_err(|e| CliError::usage(e.to_string()))?;
    let first = c
        .request("natmo/nav/ompl_circles", &batch_body)
        .map_err(|e| CliError::usage(format!("natmo/nav/ompl_circles: {e}")))?;
    let v: Value = serde_json::from_slice(&first).map_err(|e| CliError::usage(e.to_string()))?;
    let items = v["batch"].as_array().map_or(0, |b| b.len());
    let failed = v["batch"]
        .as_array()
        .map_or(0, |b| b.iter().filter(|x| x.get("error").is_some()).count());
    let mut bt: Vec<f64> = (0..30)
        .map(|_| call(&c, "natmo/nav/ompl_circles", &batch_body))
        .collect::<Result<_, _>>()?;
    let batch_q = quantiles(&mut bt);
    let rss_end = rss_mb(serve.child.id());
    let tl = throughput(
        &logged.endpoint,
        a.clients,
        a.duration,
        "natmo/nav/me570",
        &nav_body,
    )?;
    let rss_logged = rss_mb(logged.child.id());
    let _ = cl.close();
    stop(logged);
    let rrd_mb = std::fs::metadata(&rrd).map_or(f64::NAN, |m| m.len() as f64 / 1e6);
    let _ = std::fs::remove_file(&rrd);

    // Python: the client module's way (a declared querier per key) against the echo.
    let python = match &a.python {
        None => Value::Null,
        Some(py) => {
            say("python client");
            let o = Command::new(py)
                .args([
                    "-c",
                    PYTHON_BENCH,
                    &serve.endpoint,
                    &a.queries.min(2000).to_string(),
                ])
                .output()
                .map_err(|e| CliError::usage(format!("--python {}: {e}", py.display())))?;
            if !o.status.success() {
                return Err(CliError::usage(format!(
                    "--python {}: {}",
                    py.display(),
                    String::from_utf8_lossy(&o.stderr)
                        .lines()
                        .last()
                        .unwrap_or("failed")
                )));
            }
            let mut v: Value =
                serde_json::from_slice(&o.stdout).map_err(|e| CliError::usage(e.to_string()))?;
            let mut take = |k: &str| -> Vec<f64> {
                v[k].as_array_mut()
                    .map(|a| a.iter().filter_map(Value::as_f64).collect())
                    .unwrap_or_default()
            };
            let (mut pn, mut pe) = (take("nav"), take("echo"));
            let (qn, qe) = (quantiles(&mut pn), quantiles(&mut pe));
            json!({
                "nav": qn,
                "raw_echo": qe,
                "p50_ratio": qn["p50_us"].as_f64().unwrap_or(f64::NAN) / qe["p50_us"].as_f64().unwrap_or(f64::NAN),
            })
        }
    };
    let ratio = |a: &Value, b: &Value, k: &str| {
        a[k].as_f64().unwrap_or(f64::NAN) / b[k].as_f64().unwrap_or(f64::NAN)
    };
    let out = json!({
        "machine": {"cpus": std::thread::available_parallelism().map_or(0, |n| n.get())},
        "payload_bytes": {"nav_request": nav_body.len(), "nav_reply": reply_len, "echo": echo_body.len()},
        "round_trip": {
            "nav": nav_q,
            "raw_echo": echo_q,
            "p50_ratio": ratio(&nav_q, &echo_q, "p50_us"),
            "p99_ratio": ratio(&nav_q, &echo_q, "p99_us"),
        },
        "throughput_qps": {
            "clients": a.clients,
            "nav": tn,
            "raw_echo": te,
            "ratio": tn / te,
        },
        "batch_1000_ompl_circles": {"items": items, "failed": failed, "round_trip": batch_q},
        "rerun_logging": {
            "nav": nav_q,
            "nav_with_rerun_save": logged_q,
            "p50_ratio": ratio(&logged_q, &nav_q, "p50_us"),
            "p99_ratio": ratio(&logged_q, &nav_q, "p99_us"),
            "throughput_qps_with_rerun_save": tl,
            "throughput_ratio": tl / tn,
            "rss_mb_with_rerun_save": rss_logged,
            "recording_mb": rrd_mb,
        },
        "python": python,
        "serve": {
            "rss_mb_at_start": rss_start,
            "rss_mb_after_bench": rss_end,
            "startup_cold_s": cold_s,
            "startup_warm_s": serve.startup_s,
        },
    });
    let _ = c.close();
    drop(serve);
    let _ = std::fs::remove_dir_all(&cache);
    println!(
        "{}",
        if a.json {
            serde_json::to_string(&out)
        } else {
            serde_json::to_string_pretty(&out)
        }
        .unwrap_or_default()
    );
    Ok(std::process::ExitCode::SUCCESS)
}
