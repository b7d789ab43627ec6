//! `natmo attitude census|compare` as other programs use them: the JSON shapes of
//! docs/interface.md, exit codes 0/1/2, one-line errors naming the file and field, no panics.

use std::path::PathBuf;

use crate::common::natmo;

fn tmp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("natmo-attitude-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn census_json_has_the_contract_fields() {
    let o = natmo([
        "attitude",
        "census",
        "--samples",
        "40",
        "--seed",
        "3",
        "--json",
    ])
    .run();
    let r = o.json();
    let cs = r["controllers"].as_array().unwrap();
    let names: Vec<&str> = cs.iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "modified_trace",
            "trace",
            "quaternion_fixed",
            "quaternion_switch",
            "euler",
            "hybrid"
        ]
    );
    for c in cs {
        for k in [
            "name",
            "runs",
            "converged",
            "ended_at",
            "median_time_to_1deg_s",
            "median_extra_angle_rad",
        ] {
            assert!(c.get(k).is_some(), "{k} missing in {c}");
        }
        assert_eq!(c["runs"], 40);
        assert!(c["ended_at"]["identity"].as_u64().is_some());
    }
    assert_eq!(cs[0]["converged"], 40);
}

#[test]
fn census_table_and_controller_selection() {
    let o = natmo([
        "attitude",
        "census",
        "--satellite",
        "mst2011",
        "--samples",
        "8",
        "--duration",
        "150",
        "--controllers",
        "modified_trace,lee,quaternion_hybrid",
        "--reference",
        "spin",
    ])
    .run();
    let text = o.expect(0).stdout;
    assert!(
        text.contains("satellite mst2011") && text.contains("quaternion_hybrid"),
        "{text}"
    );
    assert!(
        text.lines().filter(|l| l.starts_with("lee ")).count() == 1,
        "{text}"
    );
}

#[test]
fn census_exits_1_and_lists_the_starts_the_paper_law_misses() {
    // 1 s is far too short for the slow MST body: the property fails, honestly reported.
    let o = natmo([
        "attitude",
        "census",
        "--satellite",
        "mst2011",
        "--samples",
        "5",
        "--duration",
        "1",
        "--controllers",
        "modified_trace",
    ])
    .run();
    let e = o.expect(1).stderr;
    assert!(
        e.contains("modified_trace: 5 of 5 starts did not reach the identity"),
        "{e}"
    );
    assert!(e.contains("quat [") && e.contains("omega ["), "{e}");
}

#[test]
fn compare_replays_the_published_cases_for_every_controller() {
    let o = natmo(["attitude", "compare", "--json"]).run();
    let r = o.json();
    let cases = r["cases"].as_array().unwrap();
    let names: Vec<&str> = cases.iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["mst2011", "mst2011_noise", "lee2010"]);
    for c in cases {
        assert_eq!(c["runs"].as_array().unwrap().len(), 8, "{}", c["name"]);
        assert!(c["published"].is_object());
    }
    let lee = &cases[2];
    assert!((lee["psi0"].as_f64().unwrap() - 1.9995).abs() < 1e-3);
    for run in lee["runs"].as_array().unwrap() {
        assert_eq!(run["ended_at"], "identity", "{}", run["controller"]);
    }
    let text = natmo(["attitude", "compare", "--case", "lee2010"])
        .run()
        .expect(0)
        .stdout;
    assert!(text.contains("Lee 2010 case II"));
}

fn bad(args: &[&str], needles: &[&str]) {
    let e = natmo(args).error(2);
    assert!(!e.contains("panicked"), "{e}");
    for n in needles {
        assert!(e.contains(n), "{n:?} not in {e}");
    }
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let good = "inertia = [[2, 0, 0], [0, 3, 0], [0, 0, 4]]\ndamping = [1, 1, 1]\n";
    let cases: [(&str, &str, &[&str]); 6] = [
        (
            "repeated.satellite.toml",
            "potential = [[1, 0, 0], [0, 1, 0], [0, 0, 2]]",
            &[
                "repeated.satellite.toml",
                "potential",
                "not a Morse function",
            ],
        ),
        (
            "negative.satellite.toml",
            "potential = [1, 2, 3]\ninertia_x = 1",
            &["negative.satellite.toml", "inertia_x", "unknown key"],
        ),
        (
            "nan.satellite.toml",
            "potential = [[nan, 0, 0], [0, 2, 0], [0, 0, 3]]",
            &["potential", "finite"],
        ),
        (
            "short.satellite.toml",
            "potential = [[1, 0, 0], [0, 2, 0]]",
            &["potential", "expected 3 rows"],
        ),
        (
            "indefinite.satellite.toml",
            "potential = [[1, 0, 0], [0, -2, 0], [0, 0, 3]]",
            &["potential", "positive definite"],
        ),
        (
            "spd.satellite.toml",
            "potential = [1, 2, 3]\nstiffness = 0",
            &["stiffness", "> 0"],
        ),
    ];
    for (name, extra, needles) in cases {
        let p = tmp(name, &format!("{good}{extra}\n"));
        bad(
            &[
                "attitude",
                "census",
                "--samples",
                "2",
                "--satellite",
                p.to_str().unwrap(),
            ],
            needles,
        );
    }
    let neg = tmp(
        "inertia.satellite.toml",
        "inertia = [[-2, 0, 0], [0, 3, 0], [0, 0, 4]]\ndamping = [1, 1, 1]\npotential = [1, 2, 3]\n",
    );
    bad(
        &["attitude", "census", "--satellite", neg.to_str().unwrap()],
        &["inertia", "positive definite"],
    );
    bad(
        &["attitude", "census", "--satellite", "nowhere"],
        &["no satellite \"nowhere\""],
    );
    let spread = tmp(
        "spread.satellite.toml",
        &format!("{good}potential = [1, 2, 10]\n"),
    );
    let spread = spread.to_str().unwrap();
    bad(
        &[
            "attitude",
            "census",
            "--satellite",
            spread,
            "--controllers",
            "hybrid",
        ],
        &["--controllers", "hybrid is unavailable"],
    );
    // By default hybrid is left out, with a note, and the rest runs.
    let o = natmo([
        "attitude",
        "census",
        "--satellite",
        spread,
        "--samples",
        "3",
        "--json",
        "--duration",
        "60",
    ])
    .run();
    assert!(o.stderr.contains("hybrid is unavailable"), "{}", o.stderr);
    let r = o.stdout_json();
    assert_eq!(r["controllers"].as_array().unwrap().len(), 5);
    bad(
        &["attitude", "census", "--controllers", "pid"],
        &["--controllers", "unknown controller \"pid\""],
    );
    bad(&["attitude", "census", "--noise", "1.5"], &["--noise"]);
    bad(&["attitude", "census", "--noise", "NaN"], &["--noise"]);
    bad(&["attitude", "census", "--samples", "0"], &["--samples"]);
    bad(&["attitude", "census", "--duration", "-3"], &["--duration"]);
    bad(&["attitude", "census", "--dt", "0"], &["--dt"]);
    bad(
        &["attitude", "compare", "--case", "apollo13"],
        &["--case", "unknown case"],
    );
}

#[test]
fn a_slow_satellite_converges_everywhere_with_the_default_horizon() {
    let sat = "tests/data/slow.satellite.toml";
    let o = natmo([
        "attitude",
        "census",
        "--satellite",
        sat,
        "--samples",
        "400",
        "--controllers",
        "modified_trace",
        "--json",
    ])
    .run();
    let v = o.json();
    let tau = v["slowest_time_constant_s"].as_f64().unwrap();
    let horizon = v["duration_s"].as_f64().unwrap();
    assert!(tau > 5.0, "a slow satellite: tau = {tau}");
    assert_eq!(horizon, (20.0 * tau).ceil(), "twenty time constants");
    let c = &v["controllers"][0];
    assert_eq!(c["converged"], 400);
    assert_eq!(c["ended_at"]["identity"], 400);

    // The old fixed 20 s leaves most runs unsettled; natmo says which horizon covers them.
    let o = natmo([
        "attitude",
        "census",
        "--satellite",
        sat,
        "--samples",
        "400",
        "--controllers",
        "modified_trace",
        "--duration",
        "20",
    ])
    .run();
    let o = o.expect(1);
    let out = &o.stdout;
    assert!(
        out.lines().next().unwrap().contains("20 s at dt"),
        "the header prints the horizon: {out}"
    );
    let err = &o.stderr;
    let line = err
        .lines()
        .find(|l| l.contains("ended unsettled after 20 s"))
        .unwrap_or_else(|| panic!("{err}"));
    let d: f64 = line
        .split("--duration ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|x| x.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!(d > 20.0 && d <= horizon.max(160.0), "{line}");
    // ... and it does cover them.
    let o = natmo([
        "attitude",
        "census",
        "--satellite",
        sat,
        "--samples",
        "400",
        "--controllers",
        "modified_trace",
        "--duration",
        &d.to_string(),
    ])
    .run();
    o.expect(0);
}
