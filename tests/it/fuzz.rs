//! The fuzz targets of `natmo::fuzz` (the same functions `fuzz/` runs under libFuzzer),
//! driven on stable Rust: every committed crash input in `fuzz/regressions/TARGET/`, then
//! `NATMO_FUZZ_CASES` (default 200) mutations per target of the seeds `fuzz/seeds.tsv`
//! lists. A mutation is a few byte edits (flips, deletions, insertions, duplications) and
//! number swaps (a number in the text replaced by `nan`, `inf`, `1e308`, `-0`, a string, an
//! empty array, ...), which reach past the parsers' syntax checks into the validation.
//! The mutations come from a fixed seed unless `NATMO_FUZZ_SEED` names another (a number,
//! or `random`): run `NATMO_FUZZ_SEED=random NATMO_FUZZ_CASES=5000 cargo test --release
//! --test it fuzz::` to search further than the suite does.

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The seed files of a target, from `fuzz/seeds.tsv`.
fn seeds(target: &str) -> Vec<Vec<u8>> {
    let table = std::fs::read_to_string(root().join("fuzz/seeds.tsv")).unwrap();
    let mut out = Vec::new();
    for line in table
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
    {
        let cols: Vec<&str> = line.split('\t').collect();
        if cols[0] != target {
            continue;
        }
        let suffix = cols.get(2).copied().unwrap_or("");
        let mut stack = vec![root().join(cols[1])];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap().flatten() {
                let p = e.path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.to_string_lossy().ends_with(suffix) {
                    out.push(std::fs::read(&p).unwrap());
                }
            }
        }
    }
    assert!(!out.is_empty(), "no seeds for {target} in fuzz/seeds.tsv");
    out
}

/// The committed crash inputs of a target.
fn regressions(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = root().join("fuzz/regressions").join(target);
    let mut v: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(&dir)
        .map(|rd| {
            rd.flatten()
                .map(|e| e.path())
                .filter(|p| p.is_file())
                .map(|p| {
                    let b = std::fs::read(&p).unwrap();
                    (p, b)
                })
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

const SWAPS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "-0",
    "0",
    "1e-320",
    "-1",
    "1e999",
    "18446744073709551616",
    "\"x\"",
    "[]",
    "{}",
    "true",
];

/// One edit, decoded from three random numbers.
fn mutate(data: &mut Vec<u8>, kind: u8, a: u32, b: u32) {
    let n = data.len().max(1);
    let at = a as usize % n;
    match kind % 6 {
        0 if !data.is_empty() => data[at] ^= 1 << (b % 8),
        1 if !data.is_empty() => {
            let len = (b as usize % 16).min(data.len() - at);
            data.drain(at..at + len);
        }
        2 => {
            let bytes: Vec<u8> = (0..(b % 8)).map(|i| (b >> (i % 4 * 8)) as u8).collect();
            let at = at.min(data.len());
            data.splice(at..at, bytes);
        }
        3 if !data.is_empty() => {
            let len = (b as usize % 64).min(data.len() - at);
            let chunk = data[at..at + len].to_vec();
            let to = (b as usize / 64) % data.len();
            data.splice(to..to, chunk);
        }
        _ => {
            // Replace the (a mod count)-th number of the text.
            let text = &data[..];
            let mut spans = Vec::new();
            let mut i = 0;
            while i < text.len() {
                if text[i].is_ascii_digit()
                    && (i == 0 || !(text[i - 1].is_ascii_alphanumeric() || text[i - 1] == b'_'))
                {
                    let s = if i > 0 && text[i - 1] == b'-' {
                        i - 1
                    } else {
                        i
                    };
                    let mut e = i;
                    while e < text.len()
                        && (text[e].is_ascii_digit() || matches!(text[e], b'.' | b'e' | b'E'))
                    {
                        e += 1;
                    }
                    spans.push((s, e));
                    i = e;
                } else {
                    i += 1;
                }
            }
            if let Some(&(s, e)) = spans.get(a as usize % spans.len().max(1)) {
                let swap = SWAPS[b as usize % SWAPS.len()].as_bytes().to_vec();
                data.splice(s..e, swap);
            }
        }
    }
}

fn drive(target: &str, run: fn(&[u8])) {
    for (p, bytes) in regressions(target) {
        let r = std::panic::catch_unwind(|| run(&bytes));
        assert!(
            r.is_ok(),
            "{target}: regression input {} fails",
            p.display()
        );
    }
    let seeds = seeds(target);
    for s in &seeds {
        run(s);
    }
    let cases: u32 = std::env::var("NATMO_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200);
    // A fixed seed by default, so a run is reproducible and the suite gates on the same
    // inputs every time; `NATMO_FUZZ_SEED=N` picks other inputs, `random` new ones per run.
    let seed = match std::env::var("NATMO_FUZZ_SEED").ok().as_deref() {
        None | Some("") => RngSeed::Fixed(0x6e61_746d_6f00),
        Some("random") => RngSeed::Random,
        Some(v) => RngSeed::Fixed(v.parse().expect("NATMO_FUZZ_SEED: a u64 or `random`")),
    };
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        rng_seed: seed,
        ..Config::default()
    });
    let strategy = (
        0..seeds.len(),
        proptest::collection::vec((any::<u8>(), any::<u32>(), any::<u32>()), 1..6),
    );
    runner
        .run(&strategy, |(i, edits)| {
            let mut data = seeds[i].clone();
            for (k, a, b) in edits {
                mutate(&mut data, k, a, b);
            }
            let r = std::panic::catch_unwind(|| run(&data));
            if r.is_err() {
                // Keep the input, to commit under fuzz/regressions/ once fixed.
                let dir = root().join("target/fuzz-failures").join(target);
                let file = dir.join(format!("{}-bytes", data.len()));
                let saved =
                    std::fs::create_dir_all(&dir).and_then(|_| std::fs::write(&file, &data));
                prop_assert!(
                    false,
                    "{target}: input of {} bytes fails (saved in {}: {:?}): {:?}",
                    data.len(),
                    file.display(),
                    saved,
                    String::from_utf8_lossy(&data[..data.len().min(2000)])
                );
            }
            Ok(())
        })
        .unwrap();
}

#[test]
fn world_toml() {
    drive("world_toml", natmo::fuzz::world_toml);
}

#[test]
fn satellite_toml() {
    drive("satellite_toml", natmo::fuzz::satellite_toml);
}

#[test]
fn arm_toml() {
    drive("arm_toml", natmo::fuzz::arm_toml);
}

#[test]
fn urdf() {
    drive("urdf", natmo::fuzz::urdf);
}

#[test]
fn mesh() {
    drive("mesh", natmo::fuzz::mesh);
}

#[test]
fn payload() {
    drive("payload", natmo::fuzz::payload);
}

/// The targets' own checks can fail: a world error without its file name, a reply with a
/// non-finite number and a loaded world served uncertified are what they look for; here
/// the checks are run on inputs that must pass them, and `no_null` on one that must not.
#[test]
fn the_checks_see_what_they_look_for() {
    assert!(natmo::fuzz::no_null(
        &serde_json::json!({"a": [1, 2, {"b": 3}]})
    ));
    assert!(!natmo::fuzz::no_null(&serde_json::json!({"a": [1, null]})));
    let me570 = std::fs::read(Path::new(&root()).join("worlds/me570.toml")).unwrap();
    natmo::fuzz::world_toml(&me570);
    // A nav reply at a free point has no null, and an error is one line.
    let mut req = vec![0x40 + 2];
    req.extend_from_slice(br#"{"q":[-7.5,1.5]}"#);
    natmo::fuzz::payload(&req);
    let h = natmo::fuzz::catalog().handle("natmo/nav/me570", br#"{"q":[3.75,0]}"#, None);
    let e = h.reply.unwrap_err();
    assert!(
        !e.error.contains('\n') && e.error.contains("east_rock"),
        "{e:?}"
    );
}

/// Found by the fuzz targets: finite numbers that overflow together (a velocity of 1e308)
/// once made a `null` in a nav reply; every evaluation now refuses them as a `bad_request`
/// naming the field (inputs in `fuzz/regressions/payload/`).
#[test]
fn overflowing_states_are_bad_requests_naming_the_field() {
    let c = natmo::fuzz::catalog();
    for (key, body, field) in [
        (
            "natmo/nav/me570",
            r#"{"q":[6,-5.5],"dq":[1e308,0]}"#,
            "\"dq\"",
        ),
        (
            "natmo/nav/me570",
            r#"{"q":[6,-5.5],"kd":1e308,"dq":[10,0]}"#,
            "\"dq\"",
        ),
        (
            "natmo/arm/rr",
            r#"{"q":[0.3,-0.5],"dq":[1e308,0],"target":[0.9,0.7,0]}"#,
            "\"dq\"",
        ),
        (
            "natmo/attitude/mst2011",
            r#"{"quat":[1,0,0,0],"omega":[1e308,0,0]}"#,
            "omega",
        ),
    ] {
        let e = c.handle(key, body.as_bytes(), None).reply.unwrap_err();
        assert_eq!(
            e.kind,
            natmo::service::ErrorKind::BadRequest,
            "{key} {body}: {e:?}"
        );
        assert!(
            e.error.contains(field) && !e.error.contains('\n'),
            "{key} {body}: {e:?}"
        );
    }
    // In a batch, the overflowing item fails in its place and the others answer.
    let h = c.handle(
        "natmo/nav/me570",
        br#"{"batch":[{"q":[-7.5,1.5]},{"q":[6,-5.5],"dq":[1e308,0]}]}"#,
        None,
    );
    let v: serde_json::Value = serde_json::from_slice(&h.reply.unwrap()).unwrap();
    assert!(v["batch"][0]["phi"].is_number(), "{v}");
    assert_eq!(v["batch"][1]["kind"], "bad_request", "{v}");
}
