//! The command line as other programs use it: exit codes, one-line errors, JSON shapes.

use std::path::{Path, PathBuf};

use crate::common::natmo;

fn world(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("worlds")
        .join(name)
}

fn tmp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("natmo-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn check_json_reports_the_contract_fields() {
    let r = natmo(["check", "--json"]).arg(world("me570.toml")).json();
    for key in [
        "world",
        "certified",
        "form",
        "k",
        "lambda",
        "kp",
        "kd",
        "euler_characteristic",
        "critical_points",
        "obstacles",
    ] {
        assert!(r.get(key).is_some(), "missing {key}");
    }
    assert_eq!(r["world"], "me570");
    assert_eq!(r["certified"], true);
    assert!(r["lambda"].is_null());
    assert_eq!(r["euler_characteristic"], -2);
    let cps = r["critical_points"].as_array().unwrap();
    assert_eq!(cps.iter().filter(|p| p["index"] == 0).count(), 1);
    assert_eq!(cps.iter().filter(|p| p["index"] == 1).count(), 3);
    for p in cps {
        assert!(p["q"].is_array() && p["phi"].is_number());
    }
    for o in r["obstacles"].as_array().unwrap() {
        for key in ["name", "center", "rho", "fit_error"] {
            assert!(o.get(key).is_some(), "obstacle missing {key}");
        }
    }
}

#[test]
fn a_spurious_minimum_exits_1() {
    // k fixed too small for this world: the census finds the extra minimum and says so.
    let text = std::fs::read_to_string(world("me570.toml")).unwrap() + "\n[tuning]\nk = 1\n";
    let p = tmp("me570_k1.toml", &text);
    let r = natmo(["check", "--json"])
        .arg(&p)
        .run()
        .expect(1)
        .stdout_json();
    assert_eq!(r["certified"], false);
    let v = r["violations"].as_array().unwrap();
    assert!(
        v.iter()
            .any(|s| s.as_str().unwrap().contains("spurious minimum")),
        "{v:?}"
    );
}

#[test]
fn bad_worlds_exit_2_with_one_line_naming_file_and_obstacle() {
    let cases = [
        (
            "overlap.toml",
            "dim = 2\ndestination = [8.0, 0.0]\n[workspace]\nshape = \"ball\"\ncenter = [0.0, 0.0]\nradius = 10.0\n\
             [[obstacles]]\nname = \"rock\"\nshape = \"ball\"\ncenter = [0.0, 0.0]\nradius = 2.0\n\
             [[obstacles]]\nname = \"pebble\"\nshape = \"ball\"\ncenter = [1.0, 0.0]\nradius = 2.0\n",
            "rock",
        ),
        (
            "negative.toml",
            "dim = 2\ndestination = [8.0, 0.0]\n[workspace]\nshape = \"ball\"\ncenter = [0.0, 0.0]\nradius = 10.0\n\
             [[obstacles]]\nname = \"rock\"\nshape = \"ball\"\ncenter = [0.0, 0.0]\nradius = -2.0\n",
            "rock",
        ),
        ("garbage.toml", "this is = = not toml", "garbage.toml"),
    ];
    for (name, text, must) in cases {
        let p = tmp(name, text);
        let err = natmo(["check"]).arg(&p).error(2);
        assert!(err.contains(name) && err.contains(must), "{name}: {err}");
    }
    let err = natmo(["check", "no/such/world.toml"]).error(2);
    assert!(err.contains("no/such/world.toml"), "{err}");
}

#[test]
fn nav_answers_json_lines_and_names_bad_requests() {
    let requests = [
        r#"{"q": [-7.0, 1.0]}"#,
        r#"{"q": [-7.0, 1.0], "dq": [0.5, 0.0], "kp": 2.0, "kd": 1.0}"#,
        r#"{"q": [3.75, 0.0]}"#,
        r#"{"q": [1.0]}"#,
        r#"{"q": [1.0, "x"]}"#,
        r#"{"q": [20.0, 0.0]}"#,
        r#"{"q": [-7.0, 1.0], "extra": 1}"#,
        r#"not json"#,
        r#"{"q": [-7.0, 1.0], "goal": [-7.5, 1.5]}"#,
    ];
    let input: String = requests.iter().map(|r| format!("{r}\n")).collect();
    let out = natmo(["nav"])
        .arg(world("me570.toml"))
        .stdin(input)
        .run()
        .expect(0);
    let replies: Vec<serde_json::Value> = out
        .stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(replies.len(), requests.len());
    let ok = &replies[0];
    assert!(ok["phi"].as_f64().unwrap() > 0.0 && ok["phi"].as_f64().unwrap() < 1.0);
    assert_eq!(ok["free"], true);
    assert_eq!(ok["grad"].as_array().unwrap().len(), 2);
    // u = -kp grad - kd dq and energy = |dq|²/2 + kp phi with the given gains
    let r = &replies[1];
    let g: Vec<f64> = r["grad"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let u: Vec<f64> = r["u"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!((u[0] - (-2.0 * g[0] - 0.5)).abs() < 1e-12);
    assert!((u[1] - (-2.0 * g[1])).abs() < 1e-12);
    let e = r["energy"].as_f64().unwrap();
    assert!((e - (0.125 + 2.0 * r["phi"].as_f64().unwrap())).abs() < 1e-12);
    for (i, needle) in [
        (2, "east_rock"),
        (3, "q"),
        (4, "q"),
        (5, "workspace"),
        (6, "extra"),
        (7, "not JSON"),
    ] {
        assert_eq!(
            replies[i]["kind"], "bad_request",
            "reply {i}: {}",
            replies[i]
        );
        assert!(
            replies[i]["error"].as_str().unwrap().contains(needle),
            "reply {i}: {}",
            replies[i]
        );
    }
    // The goal override is re-tuned: phi vanishes at the new goal's neighbourhood.
    let g = &replies[8];
    assert!(
        g["phi"].as_f64().unwrap() < ok["phi"].as_f64().unwrap(),
        "{g}"
    );
}

#[test]
fn sim_json_runs_reach_and_sample_every_tenth_of_a_second() {
    let r = natmo(["sim", "--json", "--start", "-7.5,1.5", "--start", "1.5,7.5"])
        .arg(world("me570.toml"))
        .json();
    let runs = r["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    for run in runs {
        for key in [
            "start",
            "reached",
            "collided",
            "steps",
            "time_s",
            "min_clearance",
            "trajectory",
        ] {
            assert!(run.get(key).is_some(), "missing {key}");
        }
        assert_eq!(run["reached"], true);
        assert_eq!(run["collided"], false);
        let traj = run["trajectory"].as_array().unwrap();
        let t = run["time_s"].as_f64().unwrap();
        // samples at most 0.1 s apart
        assert!(
            traj.len() as f64 >= t / 0.1,
            "{} samples for {t} s",
            traj.len()
        );
        let last: Vec<f64> = traj
            .last()
            .unwrap()
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let d = ((last[0] - 7.25).powi(2) + last[1].powi(2)).sqrt();
        assert!(d < 1e-3);
    }
    // A start inside an obstacle is bad input.
    let err = natmo(["sim", "--start", "3.75,0"])
        .arg(world("me570.toml"))
        .error(2);
    assert!(err.contains("east_rock"), "{err}");
    natmo(["sim", "--start", "nan,0"])
        .arg(world("me570.toml"))
        .error(2);
    natmo(["sim", "--tolerance", "-1"])
        .arg(world("me570.toml"))
        .error(2);
}

#[test]
fn sim_accepts_an_arm_in_place_of_a_world() {
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join("rr.urdf");
    let r = natmo(["sim", "--json", "--no-trajectory"])
        .arg(&urdf)
        .json();
    assert_eq!(r["runs"][0]["reached"], true, "{r}");
    natmo(["sim", "--start", "1,2", "--start", "3,4"])
        .arg(&urdf)
        .error(2);
}

#[test]
fn command_line_errors_are_one_line_naming_the_flag_and_exit_2() {
    for (args, want) in [
        (vec!["sim", "worlds/me570.toml", "--bogus"], "--bogus"),
        (vec!["sim"], "<WORLD>"),
        (
            vec!["check", "worlds/me570.toml", "--census-starts", "x"],
            "--census-starts",
        ),
        (vec!["attitude", "census", "--samples"], "--samples"),
        (vec!["frobnicate"], "frobnicate"),
        (vec!["cspace", "robots/rr.urdf"], "--obstacles"),
        // A negative number is a value out of range, not an unknown flag.
        (
            vec!["check", "worlds/me570.toml", "--census-starts", "-5"],
            "'--census-starts <CENSUS_STARTS>': must be a whole number > 0",
        ),
        (
            vec!["sim", "worlds/me570.toml", "--kp", "-1"],
            "'--kp <KP>': must be a number ≥ 0",
        ),
        (
            vec!["arena", "--trials", "-2"],
            "'--trials <TRIALS>': must be a whole number ≥ 0",
        ),
        (
            vec!["attitude", "census", "--noise", "-5"],
            "--noise: must be a number in [0, 1)",
        ),
        (
            vec!["attitude", "census", "--omega-max", "-5"],
            "--omega-max: must be a finite number ≥ 0",
        ),
        (
            vec!["attitude", "census", "--tolerance", "-5"],
            "--tolerance: must be a number of degrees in (0, 180)",
        ),
        (
            vec!["attitude", "census", "--duration", "-5"],
            "--duration: must be a number in (0, 1e5]",
        ),
        (
            vec!["attitude", "census", "--dt", "-5"],
            "--dt: must be in [1e-6",
        ),
        // `--starts 0` would print a summary of no run.
        (
            vec!["sim", "worlds/me570.toml", "--starts", "0"],
            "'--starts <STARTS>': must be a whole number > 0",
        ),
        // clap's suggestion stays in the one line.
        (
            vec!["check", "worlds/me570.toml", "--jsn"],
            "unexpected argument '--jsn' found (did you mean '--json'?) (see `natmo check --help`)",
        ),
        (vec!["chek"], "(did you mean 'check'?)"),
    ] {
        let out = natmo(&args).run();
        let err = out.error(2);
        assert!(
            err.starts_with("error: ") && err.contains(want),
            "{args:?}: {err}"
        );
        assert!(out.stdout.is_empty(), "{args:?}");
    }
    // --help stays as clap renders it.
    let out = natmo(["sim", "--help"]).run().expect(0);
    assert!(out.stdout.lines().count() > 10);
}
