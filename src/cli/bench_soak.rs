//! `natmo bench soak`: a `natmo serve` child under a steady load of many clients asking a
//! mix of keys, for minutes; every reply checked, latency and the service's resident memory
//! recorded window by window, so that a leak or a slowdown shows as a trend.
//!
//! Every request of the mix is asked once before the load starts; that first reply is its
//! reference, and every later reply to the same request must be the same bytes (the
//! service is deterministic; a plan's `time_s`, its wall time, is set to 0 on both sides), so a reply that answers another request, or a corrupted one,
//! counts as mismatched. A request with no reply within the client's timeout counts as
//! lost.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use clap::Args;
use serde_json::{Value, json};

use super::CliError;
use super::bench_bus::{quantile, rss_mb, spawn_serve};
use natmo::bus::{Client, ClientError};

/// Arguments of `natmo bench soak`.
#[derive(Args, Debug)]
pub struct SoakArgs {
    /// Concurrent clients (each its own Zenoh session, named soak-0, soak-1, ...).
    #[arg(long, default_value_t = 16)]
    pub clients: usize,
    /// Seconds of load.
    #[arg(long, visible_alias = "seconds", default_value_t = 600.0)]
    pub duration: f64,
    /// Seconds per recorded window.
    #[arg(long, default_value_t = 10.0)]
    pub window: f64,
    /// Seconds a client waits for one reply before counting it lost.
    #[arg(long, default_value_t = 5.0)]
    pub timeout: f64,
    /// World files or folders of them served (as `natmo serve --worlds`).
    #[arg(long, num_args = 1.., value_name = "PATH", default_value = "worlds")]
    pub worlds: Vec<PathBuf>,
    /// Folder of robots served.
    #[arg(long, default_value = "robots")]
    pub robots: PathBuf,
    /// Certificate cache of the service (default: a fresh temporary folder).
    #[arg(long, value_name = "DIR")]
    pub cache: Option<PathBuf>,
    /// Print JSON only.
    #[arg(long)]
    pub json: bool,
}

/// A reply as compared: byte for byte, but for a plan's wall time (`time_s`), which varies.
fn canonical(key: &str, bytes: Vec<u8>) -> Vec<u8> {
    if !key.starts_with("natmo/plan/") {
        return bytes;
    }
    match serde_json::from_slice::<Value>(&bytes) {
        Ok(mut v) => {
            if let Some(t) = v.get_mut("time_s") {
                *t = json!(0.0);
            }
            serde_json::to_vec(&v).unwrap_or(bytes)
        }
        Err(_) => bytes,
    }
}

/// One request of the mix.
struct Ask {
    key: String,
    body: Vec<u8>,
    reference: Vec<u8>,
}

/// What the clients saw in one window.
#[derive(Default)]
struct Window {
    latencies_us: Vec<f64>,
    by_key: BTreeMap<String, u64>,
}

#[derive(Default)]
struct Tally {
    requests: AtomicU64,
    lost: AtomicU64,
    mismatched: AtomicU64,
    errors: AtomicU64,
}

fn err(e: impl std::fmt::Display) -> CliError {
    CliError::usage(e.to_string())
}

/// The mix: for the first three worlds served, nav at points round the destination (and one
/// batch of them), the world's description and a grid A* plan; the first arm's torque and
/// kinematics; the first satellite's attitude feedback. Only requests that succeed once are
/// kept.
fn mix(c: &Client) -> Result<Vec<Ask>, CliError> {
    let info: Value =
        serde_json::from_slice(&c.request("natmo/info", b"{}").map_err(err)?).map_err(err)?;
    let names = |k: &str| -> Vec<String> {
        info[k]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|v| v.as_str().map(str::to_string))
                    .collect()
            })
            .unwrap_or_default()
    };
    let mut cands: Vec<(String, String)> = Vec::new();
    for w in names("worlds").iter().take(3) {
        let rep: Value =
            serde_json::from_slice(&c.request(&format!("natmo/world/{w}"), b"{}").map_err(err)?)
                .map_err(err)?;
        let d: Vec<f64> = serde_json::from_value(rep["destination"].clone()).unwrap_or_default();
        let points: Vec<Vec<f64>> = (0..8)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 8.0;
                let mut q = d.clone();
                q[0] += 0.3 * a.cos();
                if q.len() > 1 {
                    q[1] += 0.3 * a.sin();
                }
                q
            })
            .collect();
        for q in &points {
            cands.push((
                format!("natmo/nav/{w}"),
                json!({"q": q, "dq": vec![0.05; q.len()]}).to_string(),
            ));
        }
        let batch: Vec<Value> = points.iter().map(|q| json!({ "q": q })).collect();
        cands.push((
            format!("natmo/nav/{w}"),
            json!({ "batch": batch }).to_string(),
        ));
        cands.push((format!("natmo/world/{w}"), "{}".into()));
        cands.push((
            format!("natmo/plan/astar/{w}"),
            json!({"start": points[0], "seed": 1}).to_string(),
        ));
    }
    if let Some(r) = names("robots").first() {
        let rob: Value =
            serde_json::from_slice(&c.request(&format!("natmo/robot/{r}"), b"{}").map_err(err)?)
                .map_err(err)?;
        let n = rob["joints"].as_array().map_or(0, Vec::len);
        let ee: Vec<f64> =
            serde_json::from_value(rob["links"][rob["ee"].as_str().unwrap_or("")]["xyz"].clone())
                .unwrap_or_else(|_| vec![0.5, 0.0, 0.5]);
        let target: Vec<f64> = ee.iter().map(|x| x * 0.9).collect();
        for k in 0..4 {
            let q: Vec<f64> = (0..n).map(|i| 0.1 * (k + i) as f64).collect();
            cands.push((
                format!("natmo/arm/{r}"),
                json!({"q": q, "dq": vec![0.0; n], "target": target}).to_string(),
            ));
            cands.push((format!("natmo/robot/{r}"), json!({ "q": q }).to_string()));
        }
    }
    if let Some(s) = names("satellites").first() {
        for k in 0..4 {
            let w = 0.1 * k as f64;
            cands.push((
                format!("natmo/attitude/{s}"),
                json!({"R": [[1,0,0],[0,0,-1],[0,1,0]], "omega": [w, 0.2, -w], "t": w}).to_string(),
            ));
        }
        cands.push((format!("natmo/satellite/{s}"), "{}".into()));
    }
    let mut out = Vec::new();
    for (key, body) in cands {
        if let Ok(reference) = c.request(&key, body.as_bytes()) {
            let reference = canonical(&key, reference);
            out.push(Ask {
                key,
                body: body.into_bytes(),
                reference,
            });
        }
    }
    if out.is_empty() {
        return Err(CliError::usage(
            "natmo bench soak: the service answered none of the mix's requests",
        ));
    }
    Ok(out)
}

/// Run `natmo bench soak`.
pub fn run(a: SoakArgs) -> Result<std::process::ExitCode, CliError> {
    let ok = |x: f64| x.is_finite() && x > 0.0;
    if a.clients == 0 || !ok(a.duration) || !ok(a.window) || !ok(a.timeout) || a.window > a.duration
    {
        return Err(CliError::usage(
            "--clients: at least 1; --duration, --window, --timeout: numbers > 0, --window at most --duration",
        ));
    }
    let say = |m: &str| {
        if !a.json {
            note!("natmo bench soak: {m}");
        }
    };
    let cache = a.cache.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("natmo-soak-cache-{}", std::process::id()))
    });
    say("starting natmo serve");
    let serve = spawn_serve(&a.worlds, &a.robots, &cache, &[])?;
    let pid = serve.child.id();
    let timeout = Duration::from_secs_f64(a.timeout);
    let first = super::serve::client(&serve.endpoint, None, a.timeout)?.with_name("soak-setup");
    let asks = Arc::new(mix(&first)?);
    let _ = first.close();
    let keys: Vec<&str> = {
        let mut k: Vec<&str> = asks.iter().map(|x| x.key.as_str()).collect();
        k.sort_unstable();
        k.dedup();
        k
    };
    say(&format!(
        "{} clients, {} requests in the mix over {} keys, {:.0} s in windows of {:.0} s (service pid {pid}, RSS {:.1} MB)",
        a.clients,
        asks.len(),
        keys.len(),
        a.duration,
        a.window,
        rss_mb(pid).unwrap_or(f64::NAN)
    ));
    let sessions: Vec<Client> = (0..a.clients)
        .map(|i| {
            super::serve::client(&serve.endpoint, None, a.timeout)
                .map(|c| c.with_name(format!("soak-{i}")).with_timeout(timeout))
        })
        .collect::<Result<_, _>>()?;
    let window = Arc::new(Mutex::new(Window::default()));
    let tally = Arc::new(Tally::default());
    let stop = Arc::new(AtomicBool::new(false));
    let examples: Arc<Mutex<Vec<String>>> = Arc::default();
    let t0 = Instant::now();
    let mut rows: Vec<Value> = Vec::new();
    std::thread::scope(|s| {
        for (i, c) in sessions.iter().enumerate() {
            let (asks, window, tally, stop, examples) = (
                asks.clone(),
                window.clone(),
                tally.clone(),
                stop.clone(),
                examples.clone(),
            );
            s.spawn(move || {
                // Each client walks the mix from its own offset.
                let mut j = i * 7;
                let mut local: Vec<(f64, usize)> = Vec::with_capacity(256);
                let flush = |local: &mut Vec<(f64, usize)>| {
                    if let Ok(mut w) = window.lock() {
                        for (us, k) in local.drain(..) {
                            w.latencies_us.push(us);
                            *w.by_key.entry(asks[k].key.clone()).or_default() += 1;
                        }
                    }
                };
                let mut flushed = Instant::now();
                while !stop.load(Ordering::Relaxed) {
                    let k = j % asks.len();
                    j += 1;
                    let ask = &asks[k];
                    let t = Instant::now();
                    let r = c.request(&ask.key, &ask.body);
                    let us = t.elapsed().as_secs_f64() * 1e6;
                    tally.requests.fetch_add(1, Ordering::Relaxed);
                    let note = |what: &str| {
                        if let Ok(mut e) = examples.lock()
                            && e.len() < 10
                        {
                            e.push(format!(
                                "{what}: {} {}",
                                ask.key,
                                String::from_utf8_lossy(&ask.body)
                            ));
                        }
                    };
                    match r.map(|b| canonical(&ask.key, b)) {
                        Ok(b) if b == ask.reference => local.push((us, k)),
                        Ok(_) => {
                            tally.mismatched.fetch_add(1, Ordering::Relaxed);
                            note("mismatched");
                        }
                        Err(ClientError::Service(e)) => {
                            tally.errors.fetch_add(1, Ordering::Relaxed);
                            note(&format!("error {}", e.error));
                        }
                        Err(ClientError::Transport(e)) => {
                            tally.lost.fetch_add(1, Ordering::Relaxed);
                            note(&format!("lost ({e})"));
                        }
                    }
                    // In batches, but at least ten times a second, so that a slow reply
                    // lands in (about) its own window.
                    if local.len() >= 256 || flushed.elapsed() >= Duration::from_millis(100) {
                        flush(&mut local);
                        flushed = Instant::now();
                    }
                }
                flush(&mut local);
            });
        }
        // The recorder: one row per window.
        let mut next = a.window;
        while next <= a.duration + 1e-9 {
            let wait = next - t0.elapsed().as_secs_f64();
            if wait > 0.0 {
                std::thread::sleep(Duration::from_secs_f64(wait.min(0.25)));
                continue;
            }
            let w = window
                .lock()
                .map(|mut w| std::mem::take(&mut *w))
                .unwrap_or_default();
            let mut l = w.latencies_us;
            l.sort_by(f64::total_cmp);
            let rss = rss_mb(pid);
            let row = json!({
                "t_s": next,
                "replies": l.len(),
                "per_s": l.len() as f64 / a.window,
                "p50_us": quantile(&l, 0.5),
                "p99_us": quantile(&l, 0.99),
                "max_us": l.last().copied(),
                "rss_mb": rss,
                "by_key": w.by_key,
            });
            say(&format!(
                "t = {:>5.0} s: {:>7} replies ({:>6.0}/s), p50 {:>6.0} µs, p99 {:>7.0} µs, RSS {:.1} MB; lost {}, mismatched {}, errors {}",
                next,
                l.len(),
                l.len() as f64 / a.window,
                quantile(&l, 0.5),
                quantile(&l, 0.99),
                rss.unwrap_or(f64::NAN),
                tally.lost.load(Ordering::Relaxed),
                tally.mismatched.load(Ordering::Relaxed),
                tally.errors.load(Ordering::Relaxed),
            ));
            rows.push(row);
            next += a.window;
        }
        stop.store(true, Ordering::Relaxed);
    });
    for c in sessions {
        let _ = c.close();
    }
    let elapsed = t0.elapsed().as_secs_f64();
    // Flatness: after the first minute (or the first fifth of a shorter run).
    let settle = 60.0_f64.min(a.duration / 5.0);
    let after: Vec<&Value> = rows
        .iter()
        .filter(|r| r["t_s"].as_f64().unwrap_or(0.0) > settle)
        .collect();
    let series = |k: &str| -> Vec<f64> { after.iter().filter_map(|r| r[k].as_f64()).collect() };
    let rss = series("rss_mb");
    let p99 = series("p99_us");
    let rss_growth = match (rss.first(), rss.last()) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };
    let half = p99.len() / 2;
    let median = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        quantile(&v, 0.5)
    };
    let p99_ratio = if half > 0 {
        Some(median(&p99[half..]) / median(&p99[..half]))
    } else {
        None
    };
    let out = json!({
        "clients": a.clients,
        "seconds": elapsed,
        "window_s": a.window,
        "mix": asks.iter().map(|x| x.key.clone()).collect::<Vec<_>>(),
        "requests": tally.requests.load(Ordering::Relaxed),
        "lost": tally.lost.load(Ordering::Relaxed),
        "mismatched": tally.mismatched.load(Ordering::Relaxed),
        "errors": tally.errors.load(Ordering::Relaxed),
        "examples": *examples.lock().map_err(|_| err("poisoned"))?,
        "startup_s": serve.startup_s,
        "settle_s": settle,
        "rss_growth_after_settle_mb": rss_growth,
        "p99_second_half_over_first_half": p99_ratio,
        "windows": rows,
    });
    drop(serve);
    if a.cache.is_none() {
        let _ = std::fs::remove_dir_all(&cache);
    }
    println!(
        "{}",
        serde_json::to_string_pretty(&out).map_err(|e| err(e.to_string()))?
    );
    Ok(std::process::ExitCode::SUCCESS)
}
