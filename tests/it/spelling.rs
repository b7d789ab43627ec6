//! One way to spell each thing on the command line, and the old spellings still read: the
//! new names (`--connect`, `--starts`, `--duration`, `--time-limit`) with the old ones as
//! aliases, `--worlds` taking files and folders, `[[obstacles]]` in C-space files, `--json`
//! on `arena` and `demo`, `-v`/`-q`, `natmo completions SHELL`.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common::cluster::{Scratch, Serve, query, tcp};
use crate::common::{Run, free_port, root};

/// `natmo ARGS` with the tests' certificate cache.
fn natmo(args: &[&str]) -> Run {
    crate::common::natmo(args).cached().run()
}

/// Exit 2 with one line on stderr that starts with `error: ` and contains every `want`.
fn refused(args: &[&str], want: &[&str]) -> String {
    let o = natmo(args);
    let err = o.error(2);
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    for w in want {
        assert!(err.contains(w), "{args:?}: want {w:?} in {err}");
    }
    assert!(o.stdout.is_empty(), "{args:?}");
    err
}

/// `(subcommand path, name, old spelling)`: every renamed flag.
const ALIASES: [(&[&str], &str, &str); 12] = [
    (&["sim"], "connect", "remote"),
    (&["sim"], "duration", "max-time"),
    (&["arm-sim"], "connect", "remote"),
    (&["arm-sim"], "duration", "max-time"),
    (&["attitude", "run"], "connect", "remote"),
    (&["attitude", "census"], "starts", "samples"),
    (&["arena"], "connect", "remote"),
    (&["cspace"], "duration", "max-time"),
    (&["bench", "stress"], "starts", "runs"),
    (&["bench", "bus"], "duration", "seconds"),
    (&["bench", "soak"], "duration", "seconds"),
    (&["bench", "rrt"], "time-limit", "time"),
];

/// The lines of the fish completions that complete an option of the subcommand `path`
/// (fish names the subcommands in the line's condition).
fn fish_lines<'a>(fish: &'a str, path: &[&str]) -> Vec<&'a str> {
    fish.lines()
        .filter(|l| {
            let using = format!("__fish_natmo_using_subcommand {}", path[0]);
            let at = |s: &str| {
                l.match_indices(s).any(|(i, _)| {
                    l[i + s.len()..]
                        .chars()
                        .next()
                        .is_some_and(|c| c == '"' || c == ';')
                })
            };
            at(&using)
                && match path.get(1) {
                    None => !l.contains("__fish_seen_subcommand_from"),
                    Some(sub) => at(&format!("__fish_seen_subcommand_from {sub}")),
                }
        })
        .collect()
}

/// Whether a fish `complete` line offers `--long`.
fn offers(line: &str, long: &str) -> bool {
    let words: Vec<&str> = line.split_whitespace().collect();
    words.windows(2).any(|w| w[0] == "-l" && w[1] == long)
}

#[test]
fn every_old_spelling_is_a_visible_alias_of_its_new_name() {
    let o = natmo(&["completions", "fish"]);
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    let fish = o.stdout;
    for (path, name, old) in ALIASES {
        let lines = fish_lines(&fish, path);
        assert!(
            lines.len() > 3,
            "{path:?}: {} option lines in the fish completions",
            lines.len()
        );
        // One completion line per argument: the new name and the old one on the same line
        // are one flag.
        let line = lines
            .iter()
            .find(|l| offers(l, name))
            .unwrap_or_else(|| panic!("{path:?}: no --{name}"));
        assert!(
            offers(line, old),
            "{path:?}: --{old} is not an alias of --{name}: {line}"
        );
        // ... and the old spelling names no other flag.
        assert_eq!(
            lines.iter().filter(|l| offers(l, old)).count(),
            1,
            "{path:?}: --{old}"
        );
    }
    // --help shows the alias too.
    let o = natmo(&["sim", "--help"]);
    let help = o.stdout;
    assert!(help.contains("--connect <ENDPOINT>"), "{help}");
    assert!(help.contains("[aliases: --remote]"), "{help}");
    assert!(help.contains("[aliases: --max-time]"), "{help}");
}

#[test]
fn completions_are_written_for_every_shell_and_an_unknown_shell_is_refused() {
    for shell in ["bash", "zsh", "fish", "powershell", "elvish"] {
        let o = natmo(&["completions", shell]);
        assert_eq!(o.code, Some(0), "{shell}: {}", o.stderr);
        let text = o.stdout;
        for word in ["natmo", "arena", "attitude", "census", "completions", "connect"] {
            assert!(text.contains(word), "{shell}: no {word:?}");
        }
        assert!(o.stderr.is_empty(), "{shell}: {}", o.stderr);
    }
    refused(&["completions", "tcsh"], &["tcsh", "bash"]);
    refused(&["completions"], &["<SHELL>"]);
}

#[test]
fn the_census_counts_its_starts_by_either_name() {
    let run = |flag: &str| {
        let o = natmo(&[
            "attitude",
            "census",
            "--controllers",
            "modified_trace,trace",
            flag,
            "12",
            "--seed",
            "5",
            "--json",
        ]);
        o.json()
    };
    let new = run("--starts");
    assert_eq!(new["samples"], 12, "{new}");
    assert_eq!(new["controllers"][0]["runs"], 12, "{new}");
    assert_eq!(new, run("--samples"));
    // A bad value is named as the user spelled it.
    let e = refused(&["attitude", "census", "--samples", "0"], &["--samples"]);
    assert!(!e.contains("--starts"), "{e}");
    let e = refused(&["attitude", "census", "--starts", "0"], &["--starts"]);
    assert!(!e.contains("--samples"), "{e}");
    let e = refused(&["attitude", "census", "--samples"], &["--samples"]);
    assert!(!e.contains("'--starts"), "{e}");
}

#[test]
fn a_simulation_s_duration_by_either_name() {
    let run = |flag: &str| {
        let o = natmo(&[
            "sim",
            "worlds/me570.toml",
            "--sampled",
            "--starts",
            "2",
            "--seed",
            "4",
            flag,
            "1.5",
            "--json",
            "--no-trajectory",
        ]);
        // 1.5 s is too short to reach the goal: exit 1, the runs on stdout.
        assert_eq!(o.code, Some(1), "{flag}: {}", o.stderr);
        o.stdout_json()
    };
    let new = run("--duration");
    let runs = new["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    for r in runs {
        let t = r["time_s"].as_f64().unwrap();
        assert!(t <= 1.5 + 1e-9 && t > 1.0, "{r}");
        assert_eq!(r["reached"], false);
    }
    assert_eq!(new, run("--max-time"));
    refused(
        &["sim", "worlds/me570.toml", "--max-time", "inf"],
        &["--max-time: must be a finite number > 0"],
    );
    refused(
        &["sim", "worlds/me570.toml", "--duration", "inf"],
        &["--duration: must be a finite number > 0"],
    );
}

/// `--worlds` and the endpoint flags against one service: `natmo serve --worlds` given an
/// (empty) folder and a file serves the file's world; `--connect` and its old spelling
/// `--remote` ask that service the same.
#[test]
fn a_service_of_a_folder_and_a_file_answers_connect_and_remote_alike() {
    let empty = Scratch::new("spelling-empty");
    let port = free_port();
    let serve = Serve::start(
        "spelling",
        root(),
        &[
            "--listen".into(),
            tcp(port),
            "--worlds".into(),
            empty.arg(),
            "worlds/me570.toml".into(),
            "--robots".into(),
            "robots".into(),
        ],
    );
    let endpoint = tcp(port);
    let info = query(root(), &["natmo/info", "--connect", &endpoint]);
    let info = info.json();
    assert_eq!(info["worlds"], serde_json::json!(["me570"]), "{info}");

    let json = |args: &[&str]| -> Value {
        let o = natmo(args);
        o.json()
    };
    let cases: [&[&str]; 2] = [
        &[
            "attitude",
            "run",
            "--satellite",
            "lee2010",
            "--duration",
            "3",
            "--json",
        ],
        &["sim", "worlds/me570.toml", "--start", "-7.5,1.5", "--json"],
    ];
    for args in cases {
        let with = |flag: &str| {
            let mut v = args.to_vec();
            v.extend([flag, endpoint.as_str()]);
            json(&v)
        };
        let connect = with("--connect");
        assert_eq!(connect, with("--remote"), "{args:?}");
        if args[0] == "sim" {
            assert_eq!(connect["remote"], endpoint.as_str());
            assert_eq!(connect["runs"][0]["reached"], true, "{connect}");
        } else {
            assert!(connect["samples"].as_array().unwrap().len() > 10);
        }
    }
    // A failure is named as the user spelled the flag.
    let dead = tcp(free_port());
    for flag in ["--connect", "--remote"] {
        let o = natmo(&["attitude", "run", "--duration", "1", flag, &dead]);
        let err = o.stderr;
        assert_eq!(o.code, Some(2), "{flag}: {err}");
        assert!(err.contains(flag), "{flag}: {err}");
    }
    drop(serve);
}

#[test]
fn worlds_paths_that_are_neither_a_file_nor_a_folder_are_refused_in_one_line() {
    let nope = "worlds/no-such-world.toml";
    for args in [
        vec!["serve", "--worlds", "worlds", nope],
        vec!["demo", "--worlds", nope],
        vec!["arena", "--worlds", "worlds/me570.toml", nope],
        vec!["bench", "eval", nope],
        vec!["bench", "bus", "--worlds", nope],
        vec!["bench", "soak", "--worlds", nope],
    ] {
        refused(&args, &[nope, "neither a world file nor a folder"]);
    }
}

fn copy_world(dir: &Path, name: &str) -> PathBuf {
    let to = dir.join(name);
    std::fs::copy(root().join("worlds").join(name), &to).unwrap();
    to
}

/// The `| `planner` | solved/trials |` cells of report.md's first table of each world.
fn report_solved(report: &str) -> Vec<(String, String, String)> {
    let mut out = Vec::new();
    let mut world = String::new();
    let mut first_table = false;
    for l in report.lines() {
        if let Some(w) = l.strip_prefix("### ") {
            world = w.trim().to_string();
            first_table = true;
        } else if l.starts_with("Executed on") {
            first_table = false;
        } else if first_table && l.starts_with("| `") {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            out.push((
                world.clone(),
                cells[1].trim_matches('`').to_string(),
                cells[2].to_string(),
            ));
        }
    }
    out
}

#[test]
fn arena_takes_a_folder_and_a_file_and_prints_its_tables_as_json() {
    let dir = Scratch::new("spelling-arena");
    let folder = dir.path().join("worlds");
    std::fs::create_dir_all(&folder).unwrap();
    // Sorted in the folder: me570 before star_boxes, whatever order they were written in.
    copy_world(&folder, "star_boxes.toml");
    copy_world(&folder, "me570.toml");
    let out = dir.path().join("out");
    let folder_arg = folder.display().to_string();
    let out_arg = out.display().to_string();
    let o = natmo(&[
        "arena",
        "--worlds",
        &folder_arg,
        "--worlds",
        "worlds/me570.toml",
        "--planners",
        "navfn,astar",
        "--trials",
        "2",
        "--time-limit",
        "20",
        "--out",
        &out_arg,
        "--json",
    ]);
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    // stdout is the JSON alone.
    let v = o.stdout_json();
    let files: Vec<String> = v["worlds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["file"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(
        files,
        [
            folder.join("me570.toml").display().to_string(),
            folder.join("star_boxes.toml").display().to_string(),
            "worlds/me570.toml".to_string(),
        ]
    );
    assert_eq!(v["trials"], 2);
    assert_eq!(v["planners"], serde_json::json!(["navfn", "astar"]));
    let summaries = v["summaries"].as_array().unwrap();
    assert_eq!(summaries.len(), 3 * 2, "{v}");
    // The same numbers as the tables of report.md.
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let table = report_solved(&report);
    assert_eq!(table.len(), summaries.len(), "{report}");
    for (s, (world, planner, cell)) in summaries.iter().zip(&table) {
        assert_eq!(s["world"].as_str().unwrap(), world);
        assert_eq!(s["planner"].as_str().unwrap(), planner);
        assert_eq!(*cell, format!("{}/{}", s["solved"], s["trials"]), "{s}");
        assert_eq!(s["trials"], 2);
        let t = &s["time_s"];
        assert_eq!(t.as_array().map(Vec::len), Some(3), "{s}");
    }
    assert_eq!(
        v["files"]["report"].as_str().unwrap(),
        out.join("report.md").display().to_string()
    );
}

#[test]
fn the_demo_prints_its_summary_as_json() {
    let o = natmo(&[
        "demo",
        "--worlds",
        "worlds/me570.toml",
        "--starts",
        "1",
        "--rerun",
        "off",
        "--json",
    ]);
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    let v = o.stdout_json();
    let worlds = v["worlds"].as_array().unwrap();
    assert_eq!(worlds.len(), 1, "{v}");
    assert_eq!(worlds[0]["world"], "me570");
    assert_eq!(worlds[0]["certified"], true);
    let scenarios = v["scenarios"].as_array().unwrap();
    let point = scenarios
        .iter()
        .find(|s| s["scenario"].as_str().unwrap().contains("me570"))
        .unwrap_or_else(|| panic!("{v}"));
    assert_eq!(point["runs"], 1);
    assert_eq!(point["reached"], 1);
    assert!(point["queries"].as_u64().unwrap() > 10, "{point}");
    let queries: u64 = scenarios.iter().map(|s| s["queries"].as_u64().unwrap()).sum();
    assert!(v["queries_served"].as_u64().unwrap() >= queries, "{v}");
    assert!(
        scenarios
            .iter()
            .any(|s| s["scenario"].as_str().unwrap().starts_with("satellite")),
        "{v}"
    );
    assert_eq!(v["recording"], Value::Null);
    assert_eq!(v["ok"], true);
}

/// A sphere world with one obstacle: certified in well under a second.
const SMALL: &str = "name = \"small\"\ndim = 2\ndestination = [0.0, -3.0]\n\n\
    [workspace]\nshape = \"ball\"\ncenter = [0.0, 0.0]\nradius = 5.0\n\n\
    [[obstacles]]\nname = \"rock\"\nshape = \"ball\"\ncenter = [1.0, 1.0]\nradius = 1.0\n";

#[test]
fn quiet_and_verbose_set_what_reaches_stderr() {
    let dir = Scratch::new("spelling-verbosity");
    let out = dir.path().join("dashboards").display().to_string();
    // `natmo: wrote ...` lines, one per dashboard; none under -q, before or after the
    // subcommand.
    let o = natmo(&["dashboards", "--out", &out]);
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    assert!(o.stderr.lines().count() > 2, "{}", o.stderr);
    for args in [
        ["-q", "dashboards", "--out", &out],
        ["dashboards", "--quiet", "--out", &out],
    ] {
        let o = natmo(&args);
        assert_eq!(o.code, Some(0), "{args:?}: {}", o.stderr);
        assert!(o.stderr.is_empty(), "{args:?}: {}", o.stderr);
    }
    // -v logs the tuning at info level; by default only warnings are logged.
    let world = dir.path().join("small.toml");
    std::fs::write(&world, SMALL).unwrap();
    let world = world.display().to_string();
    let info = |o: &Run| o.stderr.lines().filter(|l| l.contains(" INFO ")).count();
    let o = crate::common::natmo(["check", &world, "--sampled", "--json"])
        .env_remove("NATMO_LOG")
        .run();
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    assert_eq!(info(&o), 0, "{}", o.stderr);
    let plain: Value = o.stdout_json();
    let o = crate::common::natmo(["-v", "check", &world, "--sampled", "--json"])
        .env_remove("NATMO_LOG")
        .run();
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    assert!(info(&o) > 0, "{}", o.stderr);
    // Verbosity changes stderr, never the result.
    let verbose: Value = o.stdout_json();
    assert_eq!(plain["k"], verbose["k"]);
    assert_eq!(plain["critical_points"], verbose["critical_points"]);
    refused(&["-q", "-v", "dashboards"], &["--quiet", "--verbose"]);
}

#[test]
fn arena_s_planner_help_lists_every_planner_and_law() {
    let o = natmo(&["arena", "--help"]);
    assert_eq!(o.code, Some(0));
    let help = o.stdout;
    let start = help.find("--planners").unwrap();
    let end = help[start..].find("\n  -").map_or(help.len(), |i| start + i);
    // clap wraps the help: compare it as one line.
    let text = help[start..end].split_whitespace().collect::<Vec<_>>().join(" ");
    for p in natmo::planner::NAMES {
        assert!(text.contains(p), "planner {p} missing: {text}");
    }
    for law in natmo::sim::limited::Law::ALL {
        assert!(text.contains(law.name()), "law {} missing: {text}", law.name());
    }
    assert!(text.contains("governor"), "{text}");
}

const POSTS_OLD: &str = "[[obstacle]]\nname = \"a\"\nshape = \"ball\"\ncenter = [0.7294, 1.136, 0.0]\nradius = 0.1\n\n\
    [[obstacle]]\nname = \"b\"\nshape = \"cuboid\"\ncenter = [0.5, -1.2, 0.0]\nhalf_extents = [0.1, 0.05, 0.2]\nrpy = [0.0, 0.0, 0.4]\n";

#[test]
fn cspace_files_read_obstacles_in_either_spelling_but_not_both() {
    use natmo::robot::cspace::parse_obstacles;
    let new = POSTS_OLD.replace("[[obstacle]]", "[[obstacles]]");
    let a = parse_obstacles(POSTS_OLD).unwrap();
    let b = parse_obstacles(&new).unwrap();
    assert_eq!(a.len(), 2);
    assert_eq!(b.len(), 2);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.name, y.name);
        assert_eq!(format!("{:?}", x.pose), format!("{:?}", y.pose));
        assert_eq!(
            format!("{:?}", x.shape.shape_type()),
            format!("{:?}", y.shape.shape_type())
        );
    }
    // Both at once: one line naming the file.
    let dir = Scratch::new("spelling-cspace");
    let both = dir.path().join("both.cspace.toml");
    let mixed = format!(
        "{POSTS_OLD}\n[[obstacles]]\nname = \"c\"\nshape = \"ball\"\ncenter = [0.0, 1.4, 0.0]\nradius = 0.1\n"
    );
    std::fs::write(&both, mixed).unwrap();
    let e = natmo::robot::cspace::load_obstacles(&both).unwrap_err();
    assert!(e.contains("both.cspace.toml") && e.contains("[[obstacle]]"), "{e}");
    assert!(!e.contains('\n'), "{e}");
    let file = both.display().to_string();
    refused(
        &["cspace", "robots/rr.urdf", "--obstacles", &file, "--goal", "0,1.5"],
        &[&file, "[[obstacles]]", "[[obstacle]]"],
    );
    // The bundled files are in the new spelling and still read.
    for f in ["robots/rr.cspace.toml", "robots/planar3.cspace.toml"] {
        let text = std::fs::read_to_string(root().join(f)).unwrap();
        assert!(text.contains("[[obstacles]]") && !text.contains("[[obstacle]]"), "{f}");
        assert!(!natmo::robot::cspace::load_obstacles(&root().join(f)).unwrap().is_empty());
    }
}
