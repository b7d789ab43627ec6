//! Disturbed runs in the arena (`natmo arena --disturb N[,MAG]`): seeded velocity kicks during
//! execution. The kicked plant (the integrator restarts at a kick), the seeded schedule, the
//! tracker that replans, and the arena as a user runs it: the navigation function's law
//! recovers from every kick with no contact; a path tracker kicked hard replans and the report
//! says whether it still arrived; the same seed gives the same rows; bad values exit 2.

use std::path::Path;
use std::process::Command;

use natmo::planner::disturb::{Impulses, replan_error, track_disturbed};
use natmo::planner::execute::track;
use natmo::planner::{Problem, Termination, by_name, dist};
use natmo::sim::point_mass::{Kick, Leg, Motion};
use natmo::sim::{PointControl, PointFeedback, SimOptions};
use natmo::world::{AnyWorld, World};

fn world(path: &str) -> World<2> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    match natmo::world::load(&p).unwrap() {
        AnyWorld::D2(w) => w,
        AnyWorld::D3(_) => panic!("{path} is planar"),
    }
}

/// No force: the mass coasts.
struct Coast;
impl PointFeedback<2> for Coast {
    fn feedback(&self, _: &[f64; 2], _: &[f64; 2]) -> Result<Option<PointControl<2>>, String> {
        Ok(Some(PointControl {
            u: [0.0; 2],
            phi: 0.0,
        }))
    }
}

#[test]
fn a_kick_restarts_the_integration_at_its_time() {
    // A free mass at rest at the origin, kicked by (0.3, −0.4) at t = 1.25 and by (−0.3, 0) at
    // t = 2: it sits still until the first kick, then coasts in straight lines.
    let o = SimOptions {
        tolerance: 1e-6,
        record: true,
        ..Default::default()
    };
    let clearance = |_: &[f64; 2]| 1.0;
    let mut seen: Vec<natmo::sim::Sample<2>> = Vec::new();
    let mut m = Motion::start(&Coast, [50.0, 50.0], &clearance, &[0.0, 0.0], &o, &mut seen)
        .unwrap_or_else(|_| panic!("the start evaluates"));
    assert_eq!(
        m.advance(&Coast, 1.25, &mut seen, &mut |_| false),
        Leg::Until
    );
    assert!((m.t - 1.25).abs() < 1e-12, "{}", m.t);
    assert_eq!(m.q, [0.0, 0.0]);
    m.kick(&Coast, &[0.3, -0.4], &mut seen);
    assert_eq!(
        m.advance(&Coast, 2.0, &mut seen, &mut |_| false),
        Leg::Until
    );
    let at2 = [0.3 * 0.75, -0.4 * 0.75];
    assert!(dist(&m.q, &at2) < 1e-12, "{:?} vs {at2:?}", m.q);
    m.kick(&Coast, &[-0.3, 0.0], &mut seen);
    assert_eq!(m.dq, [0.0, -0.4]);
    assert_eq!(
        m.advance(&Coast, 4.0, &mut seen, &mut |_| false),
        Leg::Until
    );
    let at4 = [at2[0], at2[1] - 0.4 * 2.0];
    assert!(dist(&m.q, &at4) < 1e-12, "{:?} vs {at4:?}", m.q);
    // Every sample after a kick moves with the kicked velocity (no stale stage).
    for s in seen.iter().filter(|s| s.t > 2.0) {
        assert!((s.dq[0] - 0.0).abs() < 1e-12 && (s.dq[1] + 0.4).abs() < 1e-12);
    }
    // An event stops a leg after the step where it holds.
    let leg = m.advance(&Coast, 100.0, &mut seen, &mut |s| s.q[1] < -2.0);
    assert_eq!(leg, Leg::Event);
    assert!(m.q[1] < -2.0 && m.t < 100.0);
    let run = m.finish();
    assert!(!run.reached && (run.time_s - m_time(&seen)).abs() < 1e-12);
}

fn m_time(seen: &[natmo::sim::Sample<2>]) -> f64 {
    seen.last().map_or(0.0, |s| s.t)
}

#[test]
fn the_schedule_is_seeded_sized_and_early() {
    let w = world("worlds/me570.toml");
    let p = Problem::new(&w, [-7.5, 1.5], w.destination);
    let d = Impulses::parse("5,0.8").unwrap();
    assert_eq!(
        d,
        Impulses {
            count: 5,
            magnitude: 0.8
        }
    );
    let a = d.schedule(&p, 11);
    assert_eq!(a, d.schedule(&p, 11), "same seed, same kicks");
    assert_ne!(a, d.schedule(&p, 12), "another seed, other kicks");
    assert_eq!(a.len(), 5);
    let v = p.limits.speed.unwrap();
    let window = Impulses::window_s(&p);
    // d ≥ v²/a at 1 m/s and 1 m/s²: d/v cruising + v/a to speed up and slow down.
    assert_eq!(p.limits.acceleration, Some(1.0));
    let d_goal = dist(&p.start, &p.goal);
    assert!((window - (d_goal + 1.0)).abs() < 1e-9, "{window}");
    let near = Problem::new(&w, [6.85, 0.0], w.destination);
    assert!((Impulses::window_s(&near) - 2.0 * 0.4f64.sqrt()).abs() < 1e-9);
    for k in a.windows(2) {
        assert!(k[0].t <= k[1].t);
    }
    for k in &a {
        assert!(k.t >= 0.0 && k.t < window);
        assert!((dist(&k.dv, &[0.0; 2]) - 0.8 * v).abs() < 1e-12);
    }
    assert_eq!(
        Impulses::parse("2").unwrap().magnitude,
        Impulses::DEFAULT_MAGNITUDE
    );
    for bad in ["0", "-1", "x", "2,0", "2,-1", "2,nan", "2,11", "1001", "2,"] {
        assert!(Impulses::parse(bad).is_err(), "{bad} accepted");
    }
}

#[test]
fn a_tracker_without_kicks_is_the_plain_tracker_and_kicked_hard_replans() {
    let w = world("worlds/me570.toml");
    let p = Problem::new(&w, [-7.5, 1.5], w.destination);
    let rrt = by_name::<2>("rrt_connect", None).unwrap();
    let stop = Termination::default();
    let plan = rrt.solve(&p, stop, 4);
    assert!(!plan.path.is_empty());
    let (e, rec) = track_disturbed(&p, &plan, &[], &mut |_, _| panic!("no kick, no replan"));
    assert_eq!(e, track(&p, &plan.path));
    assert_eq!(rec, Default::default());
    // Kicked sideways at twice the speed limit, early: thrown off its path, it replans.
    let kicks = [Kick {
        t: 3.0,
        dv: [0.0, -2.0],
    }];
    let mut asked = Vec::new();
    let (e, rec) = track_disturbed(&p, &plan, &kicks, &mut |q, k| {
        asked.push((q.start, k));
        rrt.solve(q, stop, 4 + k as u64)
    });
    assert_eq!(rec.disturbances, 1);
    assert_eq!(rec.replans, 1, "{rec:?}");
    assert_eq!(asked.len(), 1);
    // It planned from where it stopped, off the old path by more than the threshold.
    let (from, k) = asked[0];
    assert_eq!(k, 1);
    assert!(dist(&from, &p.start) > 1.0, "{from:?}");
    assert_eq!(replan_error(p.limits), 1.0 / 8.0);
    assert!(e.reached && !e.contact, "{e:?}");
    assert_eq!(rec.recoveries, 1);
    // The same through the planner-generic executor, with the seed of the trial.
    let (e2, rec2) = natmo::planner::execute::execute_disturbed(&*rrt, &p, &plan, &kicks, stop, 4);
    assert_eq!((e2.reached, rec2.replans), (e.reached, rec.replans));
    assert_eq!(e2.time_s, e.time_s);
}

fn arena(dir: &Path, extra: &[&str]) -> std::process::Output {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    Command::new(env!("CARGO_BIN_EXE_natmo"))
        .args([
            "arena",
            "--worlds",
            "worlds/me570.toml",
            "tests/data/worlds/gap.toml",
            "--seed",
            "5",
            // Rows are compared between runs: no trial may stop on a loaded machine's clock.
            "--time-limit",
            "60",
        ])
        .args(extra)
        .arg("--out")
        .arg(dir)
        .current_dir(root)
        .env("NATMO_CACHE_DIR", root.join("target/test-cache"))
        .output()
        .unwrap()
}

/// The CSV's header and rows.
fn read_rows(dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let csv = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

/// The column `c` of a row as a number.
fn num(header: &[String], r: &[String], c: &str) -> f64 {
    let i = header.iter().position(|h| h == c).unwrap();
    r[i].parse().unwrap()
}

/// The column `c` of a row.
fn txt<'a>(header: &[String], r: &'a [String], c: &str) -> &'a str {
    let i = header.iter().position(|h| h == c).unwrap();
    &r[i]
}

/// What holds for every disturbed row: recoveries and replans within the kicks; an arrival
/// without contact recovers from every kick, a motion that does not arrive from none.
fn check_counts(header: &[String], r: &[String]) {
    let (kicks, rec, replans) = (
        num(header, r, "disturbances"),
        num(header, r, "recoveries"),
        num(header, r, "replans"),
    );
    assert!(rec <= kicks && replans <= kicks, "{r:?}");
    if txt(header, r, "exec_reached") == "true" && txt(header, r, "exec_contact") == "false" {
        assert_eq!(
            rec, kicks,
            "arrived without contact: every kick recovered {r:?}"
        );
    }
    if txt(header, r, "exec_reached") == "false" {
        assert_eq!(rec, 0.0, "{r:?}");
    }
    assert_eq!(replans > 0.0, num(header, r, "replan_s") > 0.0, "{r:?}");
}

#[test]
fn disturbed_navfn_recovers_from_every_kick_and_rows_repeat() {
    let out = std::env::temp_dir().join(format!("natmo-arena-kicked-{}", std::process::id()));
    let args = [
        "--planners",
        "navfn,apf,rrt_connect",
        "--trials",
        "8",
        "--disturb",
        "3",
    ];
    let o = arena(&out, &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (h, rows) = read_rows(&out);
    let n = h.len();
    // The new columns come last, the old ones keep their places.
    assert_eq!(
        &h[n - 4..],
        ["disturbances", "recoveries", "replans", "replan_s"]
    );
    assert_eq!(h[n - 5], "saturated_s");
    assert_eq!(rows.len(), 2 * 8 * 3);
    for r in &rows {
        check_counts(&h, r);
        if txt(&h, r, "planner") == "navfn" {
            // Every kick lands while the motion is under way; the law needs no replan,
            // arrives, and touches nothing.
            assert_eq!(num(&h, r, "disturbances"), 3.0, "{r:?}");
            assert_eq!(num(&h, r, "replans"), 0.0, "{r:?}");
            assert_eq!(
                txt(&h, r, "exec_reached"),
                "true",
                "navfn did not recover: {r:?}"
            );
            assert_eq!(txt(&h, r, "exec_contact"), "false", "navfn touched: {r:?}");
            assert_eq!(num(&h, r, "recoveries"), 3.0);
            assert!(num(&h, r, "exec_min_clearance") > 0.0);
        }
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("--disturb 3,0.5"), "{report}");
    for world in ["me570", "gap"] {
        let k = rows
            .iter()
            .filter(|r| txt(&h, r, "world") == world && txt(&h, r, "planner") == "navfn")
            .count();
        let line = format!("| `navfn` | {k}/{k} | {} | {} | 0 |", 3 * k, 3 * k);
        assert!(report.contains(&line), "{line} not in {report}");
    }
    // The same seed, the same rows (wall times aside).
    let again = arena(&out.join("again"), &args);
    assert!(again.status.success());
    let (_, rows2) = read_rows(&out.join("again"));
    let strip = |rs: &[Vec<String>]| -> Vec<Vec<String>> {
        rs.iter()
            .map(|r| {
                let mut r = r.clone();
                for c in ["time_s", "first_command_s", "replan_s"] {
                    let i = h.iter().position(|x| x == c).unwrap();
                    r[i].clear();
                }
                r
            })
            .collect()
    };
    assert_eq!(strip(&rows), strip(&rows2));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn path_trackers_kicked_hard_replan() {
    let out = std::env::temp_dir().join(format!("natmo-arena-hard-{}", std::process::id()));
    let o = arena(
        &out,
        &[
            "--planners",
            "rrt_connect,prm,astar",
            "--trials",
            "6",
            "--disturb",
            "2,1.5",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (h, rows) = read_rows(&out);
    assert_eq!(rows.len(), 2 * 6 * 3);
    let planners = ["rrt_connect", "prm", "astar"];
    let mut replanned = [0usize; 3];
    let mut arrived = [0usize; 3];
    for r in &rows {
        check_counts(&h, r);
        let i = planners
            .iter()
            .position(|p| *p == txt(&h, r, "planner"))
            .unwrap();
        if num(&h, r, "replans") > 0.0 {
            replanned[i] += 1;
            if txt(&h, r, "exec_reached") == "true" {
                arrived[i] += 1;
            }
        }
    }
    assert!(
        replanned.iter().all(|&k| k > 0),
        "every tracker replans at least once when kicked at 1.5 v_max: {replanned:?}"
    );
    assert!(
        arrived.iter().any(|&k| k > 0),
        "no replanned motion arrived: {arrived:?}"
    );
    // The report says how many arrived, planner by planner and world by world.
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for world in ["me570", "gap"] {
        for p in planners {
            let mine: Vec<&Vec<String>> = rows
                .iter()
                .filter(|r| txt(&h, r, "world") == world && txt(&h, r, "planner") == p)
                .collect();
            let reached = mine
                .iter()
                .filter(|r| txt(&h, r, "exec_reached") == "true")
                .count();
            let replans: f64 = mine.iter().map(|r| num(&h, r, "replans")).sum();
            let line = format!("| `{p}` | {reached}/{} |", mine.len());
            assert!(report.contains(&line), "{line} not in {report}");
            assert!(
                report.contains(&format!(" | {replans} | ")),
                "{p} in {world}: {replans} replans not in the report"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn undisturbed_rows_have_no_kicks_and_bad_values_exit_2() {
    let out = std::env::temp_dir().join(format!("natmo-arena-undisturbed-{}", std::process::id()));
    let o = arena(&out, &["--planners", "navfn,astar", "--trials", "3"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = read_rows(&out);
    let n = header.len();
    for r in &rows {
        assert_eq!(&r[n - 4..n - 1], ["0", "0", "0"], "{r:?}");
        assert_eq!(r[n - 1].parse::<f64>().unwrap(), 0.0, "{r:?}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(!report.contains("Disturbed"), "{report}");
    for bad in ["0", "x", "3,-1", "3,nan", "3,0", "2,abc", "100000"] {
        let o = arena(&out.join("bad"), &["--disturb", bad]);
        assert_eq!(o.status.code(), Some(2), "--disturb {bad}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains("--disturb"), "{err}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
