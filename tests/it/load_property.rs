//! The property of every load: a world file that natmo reads is either served with a
//! certified function or refused with one line — nothing in between. Checked on the three
//! ways a world gets in (the folders at start-up, `natmo/load/world/...`, a live reload),
//! for the bundled worlds, the test worlds and a seeded set of edits of two bundled ones:
//! obstacles grown until they touch, destinations moved into obstacles and out of the
//! workspace, `k` fixed too low, numbers replaced by `nan`, `inf` and `1e308`.
//!
//! For a served world: its certificate says certified, and `natmo/nav` on a grid over the
//! workspace answers finite numbers with φ in [0, 1] where the point is free and a one-line
//! `bad_request` where it is not (never `internal`, never a `null`). For a refused one: one
//! line, naming the file (or the loaded name), and what was served before is unchanged.

use natmo::certify::cache::CertCache;
use natmo::service::watch::Reload;
use natmo::service::{Catalog, CatalogOptions, ErrorKind};
use serde_json::Value;

use crate::common::cluster::Scratch;
use crate::common::{cache_dir, root};

/// A small deterministic generator (the edits must be the same on every run).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    fn pick<'a, T>(&mut self, v: &'a [T]) -> &'a T {
        &v[self.next() as usize % v.len()]
    }
    fn unit(&mut self) -> f64 {
        (self.next() % 1_000_000) as f64 / 1_000_000.0
    }
}

/// The spans of the numbers of `text` outside comments.
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let (mut i, mut line_start, mut in_comment) = (0, true, false);
    while i < b.len() {
        if line_start {
            in_comment = b[i] == b'#';
        }
        line_start = b[i] == b'\n';
        if !in_comment
            && b[i].is_ascii_digit()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'))
        {
            let s = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
            let mut e = i;
            while e < b.len() && (b[e].is_ascii_digit() || b[e] == b'.') {
                e += 1;
            }
            spans.push((s, e));
            i = e;
            continue;
        }
        i += 1;
    }
    spans
}

/// `text` with its `n`-th number (modulo their count) replaced by `with(number)`.
fn replace_number(text: &str, n: usize, with: impl FnOnce(f64) -> String) -> String {
    let spans = numbers(text);
    if spans.is_empty() {
        return text.to_string();
    }
    let (s, e) = spans[n % spans.len()];
    let v: f64 = text[s..e].parse().unwrap_or(1.0);
    format!("{}{}{}", &text[..s], with(v), &text[e..])
}

/// The edited worlds: `(label, text)`, each named `name` in its `name = ...` line.
fn edits() -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut rng = Lcg(20261217);
    for base in ["me570", "star_boxes"] {
        let text =
            std::fs::read_to_string(root().join("worlds").join(format!("{base}.toml"))).unwrap();
        for i in 0..14 {
            let name = format!("{base}_edit{i}");
            let renamed =
                text.replace(&format!("name = \"{base}\""), &format!("name = \"{name}\""));
            let edited = match i % 7 {
                // A number scaled: radii and sizes grow into their neighbours, centres move.
                0 | 1 => {
                    let n = rng.next() as usize;
                    let f = *rng.pick(&[0.5, 1.3, 1.8, 2.5]);
                    replace_number(&renamed, n, |v| format!("{}", v * f))
                }
                // The destination moved anywhere in the workspace's box (into an obstacle, or out).
                2 | 3 => {
                    let (x, y) = (rng.unit() * 24.0 - 12.0, rng.unit() * 24.0 - 12.0);
                    let line = renamed
                        .lines()
                        .find(|l| l.starts_with("destination"))
                        .unwrap()
                        .to_string();
                    renamed.replace(&line, &format!("destination = [{x:.3}, {y:.3}]"))
                }
                // k fixed (too low for most worlds).
                4 => {
                    let k = rng.pick(&[1, 2]);
                    if renamed.contains("[tuning]") {
                        renamed.replace("[tuning]", &format!("[tuning]\nk = {k}"))
                    } else {
                        format!("{renamed}\n[tuning]\nk = {k}\n")
                    }
                }
                // A non-finite or overflowing number.
                _ => {
                    let n = rng.next() as usize;
                    let bad = rng
                        .pick(&["nan", "inf", "-inf", "1e308", "1e999"])
                        .to_string();
                    replace_number(&renamed, n, |_| bad)
                }
            };
            out.push((format!("{base} edit {i}"), edited));
        }
    }
    out
}

/// Held while the start-up test certifies the edits (in parallel, as `load_folders` does),
/// and taken by the reload test before it starts: the certificate cache ignores a world's
/// name, so the reload test then reads the edits' certificates instead of tuning each one
/// again one after another (it still tunes any the start-up test did not reach, and checks
/// every served function on its grid either way).
static CERTIFYING_EDITS: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn catalog() -> Catalog {
    Catalog::new(CatalogOptions {
        allow_load: true,
        cache: CertCache::new(Some(cache_dir())),
        ..Default::default()
    })
}

/// A served world's function on a grid over `[-12, 12]^d`: every reply finite, φ in [0, 1],
/// every refusal a one-line `bad_request`.
fn check_served(c: &Catalog, name: &str) {
    let w = c
        .world(name)
        .unwrap_or_else(|| panic!("{name}: reported served, not found"));
    assert!(w.certified(), "{name}: served uncertified");
    let desc: Value = serde_json::from_slice(
        &c.handle(&format!("natmo/world/{name}"), b"{}", None)
            .reply
            .unwrap(),
    )
    .unwrap();
    let dim = desc["dim"].as_u64().unwrap() as usize;
    let steps: usize = if dim == 2 { 9 } else { 5 };
    let mut free = 0;
    let total = steps.pow(dim as u32);
    for idx in 0..total {
        let mut q = Vec::new();
        let mut r = idx;
        for _ in 0..dim {
            q.push(-12.0 + 24.0 * (r % steps) as f64 / (steps - 1) as f64 + 0.0137);
            r /= steps;
        }
        let body = serde_json::json!({ "q": q }).to_string();
        match c
            .handle(&format!("natmo/nav/{name}"), body.as_bytes(), None)
            .reply
        {
            Ok(bytes) => {
                let v: Value = serde_json::from_slice(&bytes).unwrap();
                assert!(natmo::fuzz::no_null(&v), "{name} at {q:?}: {v}");
                let phi = v["phi"].as_f64().unwrap();
                assert!((0.0..=1.0).contains(&phi), "{name} at {q:?}: phi {phi}");
                free += 1;
            }
            Err(e) => {
                assert_eq!(e.kind, ErrorKind::BadRequest, "{name} at {q:?}: {e:?}");
                assert!(!e.error.contains('\n'), "{e:?}");
            }
        }
    }
    assert!(free > 0, "{name}: no free point on the grid");
}

fn one_line(msg: &str, names: &str) {
    assert!(!msg.contains('\n') && !msg.trim().is_empty(), "{msg:?}");
    assert!(msg.contains(names), "{msg:?} does not name {names}");
}

/// Start-up: every file of a folder of bundled, test and edited worlds is served certified
/// or in `skipped` with one line naming it, and nothing else.
#[test]
fn every_world_file_is_served_certified_or_skipped_with_one_line() {
    let dir = Scratch::new("load-property");
    let mut files = Vec::new();
    for n in ["me570", "star_boxes", "star_ellipses"] {
        let f = dir.path().join(format!("{n}.toml"));
        std::fs::copy(root().join("worlds").join(format!("{n}.toml")), &f).unwrap();
        files.push(f);
    }
    for e in std::fs::read_dir(root().join("tests/data/worlds"))
        .unwrap()
        .flatten()
    {
        let f = dir.path().join(e.file_name());
        std::fs::copy(e.path(), &f).unwrap();
        files.push(f);
    }
    for (i, (_, text)) in edits().iter().enumerate() {
        let f = dir.path().join(format!("edit{i:02}.toml"));
        std::fs::write(&f, text).unwrap();
        files.push(f);
    }
    let empty = Scratch::new("load-property-robots");
    let c = catalog();
    let certifying = CERTIFYING_EDITS.lock().unwrap_or_else(|e| e.into_inner());
    let r = c.load_folders(dir.path(), empty.path(), &|_| {});
    drop(certifying);
    for line in &r.skipped {
        assert!(!line.contains('\n'), "{line:?}");
    }
    let mut served = 0;
    let mut refused = 0;
    for f in &files {
        let shown = f.display().to_string();
        let lines: Vec<&String> = r.skipped.iter().filter(|l| l.starts_with(&shown)).collect();
        let text = std::fs::read_to_string(f).unwrap();
        let name = text
            .lines()
            .find_map(|l| l.strip_prefix("name = \""))
            .and_then(|l| l.split('"').next())
            .map(str::to_string);
        let is_served = name.as_deref().is_some_and(|n| c.world(n).is_some());
        match (is_served, lines.len()) {
            (true, 0) => {
                check_served(&c, name.as_deref().unwrap());
                served += 1;
            }
            (false, 1) => refused += 1,
            (s, n) => panic!("{shown}: served {s} with {n} skipped lines: {lines:?}"),
        }
    }
    eprintln!("load property at start-up: {served} served certified, {refused} refused");
    assert_eq!(served + refused, files.len());
    // The edits reach both outcomes (else they test nothing).
    assert!(
        served > 3 && refused > 3,
        "{served} served, {refused} refused"
    );
}

/// Over the bus and by live reload: a load that succeeds serves a certified world, one that
/// fails is one line and leaves the previous world answering exactly as before.
#[test]
fn loads_and_reloads_serve_certified_or_change_nothing() {
    drop(CERTIFYING_EDITS.lock().unwrap_or_else(|e| e.into_inner()));
    let c = catalog();
    let me570 = std::fs::read_to_string(root().join("worlds/me570.toml")).unwrap();
    let dir = Scratch::new("reload-property");
    let file = dir.path().join("slot.toml");
    let slot = me570.replace("name = \"me570\"", "name = \"slot\"");
    std::fs::write(&file, &slot).unwrap();
    assert!(matches!(c.reload_file(&file, true), Reload::Served { .. }));
    c.handle("natmo/load/world/bus_slot", me570.as_bytes(), None)
        .reply
        .unwrap();
    let probe = br#"{"q":[-7.5,1.5],"dq":[0.1,0.2]}"#;
    let before_bus = c.handle("natmo/nav/bus_slot", probe, None).reply.unwrap();
    let before_file = c.handle("natmo/nav/slot", probe, None).reply.unwrap();

    let (mut ok, mut refused) = (0, 0);
    for (label, text) in edits() {
        let text = text.replace("name = \"me570_edit", "name = \"slot_edit");
        // Over the bus, under the fixed name bus_slot.
        let h = c.handle("natmo/load/world/bus_slot", text.as_bytes(), None);
        // By reload of slot.toml, with its name kept "slot".
        let first = text.lines().find(|l| l.starts_with("name = ")).unwrap();
        let renamed = text.replacen(first, "name = \"slot\"", 1);
        std::fs::write(&file, &renamed).unwrap();
        let r = c.reload_file(&file, true);
        match (&h.reply, &r) {
            (Ok(_), Reload::Served { .. }) => {
                check_served(&c, "bus_slot");
                check_served(&c, "slot");
                ok += 1;
                // Serve the original again for the next edit's comparison.
                c.handle("natmo/load/world/bus_slot", me570.as_bytes(), None)
                    .reply
                    .unwrap();
                std::fs::write(&file, &slot).unwrap();
                assert!(matches!(c.reload_file(&file, true), Reload::Served { .. }));
            }
            (Err(e), Reload::Rejected { reason, .. }) => {
                one_line(&e.error, "bus_slot");
                assert!(
                    matches!(e.kind, ErrorKind::BadRequest | ErrorKind::Infeasible),
                    "{label}: {e:?}"
                );
                one_line(reason, &file.display().to_string());
                assert!(reason.ends_with("(the previous version, if any, stays served)"));
                assert_eq!(
                    c.handle("natmo/nav/bus_slot", probe, None).reply.unwrap(),
                    before_bus,
                    "{label}: a refused load changed what is served"
                );
                assert_eq!(
                    c.handle("natmo/nav/slot", probe, None).reply.unwrap(),
                    before_file,
                    "{label}: a refused reload changed what is served"
                );
                refused += 1;
            }
            (a, b) => panic!(
                "{label}: the bus said {}, the reload {b}: the same text must get the same answer",
                match a {
                    Ok(_) => "served".to_string(),
                    Err(e) => format!("{e:?}"),
                }
            ),
        }
    }
    eprintln!("load property over the bus and by reload: {ok} served certified, {refused} refused");
    assert!(ok > 3 && refused > 3, "{ok} served, {refused} refused");
}
