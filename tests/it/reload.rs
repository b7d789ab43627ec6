//! Live reload (`natmo serve --watch-interval`): a real `natmo serve` process watching a
//! scratch folder, queried over Zenoh while its files are edited, broken, fixed and added.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

use natmo::bus::Client;
use serde_json::Value;

use crate::common::cluster::{Scratch, Serve, tcp};
use crate::common::{free_port, root, wait_until};

fn json(c: &Client, key: &str, payload: &str) -> Result<Value, String> {
    c.request(key, payload.as_bytes())
        .map(|b| serde_json::from_slice(&b).unwrap())
        .map_err(|e| format!("{e:?}"))
}

fn destination(c: &Client, world: &str) -> Vec<f64> {
    let w = json(c, &format!("natmo/world/{world}"), "{}").unwrap();
    serde_json::from_value(w["destination"].clone()).unwrap()
}

#[test]
fn edits_are_served_once_certified_and_broken_edits_keep_the_previous_version() {
    let worlds = Scratch::worlds(&["me570"]);
    let robots = Scratch::new("robots");
    let file = worlds.path().join("me570.toml");
    let original = std::fs::read_to_string(&file).unwrap();
    let port = free_port();
    let s = Serve::start(
        "watch",
        root(),
        &[
            "--listen".into(),
            tcp(port),
            "--worlds".into(),
            worlds.arg(),
            "--robots".into(),
            robots.arg(),
            "--watch-interval".into(),
            "0.2".into(),
        ],
    );
    let c = Client::connect(&tcp(port)).unwrap();
    assert_eq!(destination(&c, "me570"), vec![7.25, 0.0]);

    // A client steering in me570 the whole time: never an error, never a non-finite number.
    let stop = Arc::new(AtomicBool::new(false));
    let (asked, failed) = (Arc::new(AtomicU64::new(0)), Arc::new(AtomicU64::new(0)));
    let steer = {
        let (stop, asked, failed) = (stop.clone(), asked.clone(), failed.clone());
        let endpoint = tcp(port);
        std::thread::spawn(move || {
            let c = Client::connect(&endpoint).unwrap();
            while !stop.load(Ordering::Relaxed) {
                asked.fetch_add(1, Ordering::Relaxed);
                match json(&c, "natmo/nav/me570", r#"{"q":[-7.5,1.5],"dq":[0.1,0]}"#) {
                    Ok(v) if v["phi"].is_number() && v["u"][1].is_number() => {}
                    _ => {
                        failed.fetch_add(1, Ordering::Relaxed);
                    }
                }
                std::thread::sleep(Duration::from_millis(5));
            }
        })
    };

    // 1. An edit: the course's second goal. Served once re-certified.
    std::fs::write(
        &file,
        original.replace("destination = [7.25, 0.0]", "destination = [8.25, 0.0]"),
    )
    .unwrap();
    wait_until(
        "the edited destination served",
        Duration::from_secs(60),
        || (destination(&c, "me570") == vec![8.25, 0.0], s.said()),
    );
    // The line follows the swap (and a reader thread carries it): wait for it too.
    wait_until("the reload said on stderr", Duration::from_secs(30), || {
        (s.log().contains("natmo: reloaded"), s.said())
    });

    // 2. Garbage in place of the file: the previous version stays, one line says why.
    std::fs::write(&file, "]]] this is not a world file {{{\n").unwrap();
    wait_until(
        "the broken edit reported on natmo/info",
        Duration::from_secs(30),
        || {
            let info = json(&c, "natmo/info", "{}").unwrap();
            let reported = info["reload_errors"]
                .as_array()
                .is_some_and(|a| a.iter().any(|l| l.as_str().unwrap().contains("me570.toml")));
            (reported, s.said())
        },
    );
    let info = json(&c, "natmo/info", "{}").unwrap();
    let line = info["reload_errors"][0].as_str().unwrap();
    assert!(
        !line.contains('\n') && line.contains("stays served"),
        "{line}"
    );
    wait_until(
        "the broken edit said on stderr",
        Duration::from_secs(30),
        || {
            (
                s.log().lines().any(|l| {
                    l.starts_with("natmo: ") && l.contains("me570.toml") && l.contains("TOML")
                }),
                s.said(),
            )
        },
    );
    assert_eq!(destination(&c, "me570"), vec![8.25, 0.0]);

    // 3. A valid file that does not certify (k fixed far too low): also kept out.
    std::fs::write(&file, format!("{original}\n[tuning]\nk = 1\n")).unwrap();
    wait_until(
        "the uncertified edit reported",
        Duration::from_secs(60),
        || {
            let info = json(&c, "natmo/info", "{}").unwrap();
            let reported = info["reload_errors"].as_array().is_some_and(|a| {
                a.iter()
                    .any(|l| l.as_str().unwrap().contains("not certified"))
            });
            (reported, s.said())
        },
    );
    assert_eq!(destination(&c, "me570"), vec![8.25, 0.0]);

    // 4. Fixed: served, and the error is gone.
    std::fs::write(&file, &original).unwrap();
    wait_until("the fixed file served", Duration::from_secs(60), || {
        (destination(&c, "me570") == vec![7.25, 0.0], s.said())
    });
    // The error is cleared just after the swap.
    wait_until(
        "the error cleared from natmo/info",
        Duration::from_secs(30),
        || {
            (
                json(&c, "natmo/info", "{}").unwrap()["reload_errors"] == serde_json::json!([]),
                s.said(),
            )
        },
    );

    // 5. New files: a world and a satellite, served under their names.
    std::fs::write(
        worlds.path().join("second.toml"),
        original.replace("name = \"me570\"", "name = \"second\""),
    )
    .unwrap();
    std::fs::write(
        robots.path().join("spare.satellite.toml"),
        std::fs::read_to_string(root().join("robots/mst2011.satellite.toml"))
            .unwrap()
            .replace("name = \"mst2011\"", "name = \"spare\""),
    )
    .unwrap();
    wait_until(
        "the new world and satellite answered",
        Duration::from_secs(60),
        || {
            (
                json(&c, "natmo/nav/second", r#"{"q":[-7.5,1.5]}"#).is_ok()
                    && json(
                        &c,
                        "natmo/attitude/spare",
                        r#"{"R":[[1,0,0],[0,1,0],[0,0,1]],"omega":[0,0,0.1]}"#,
                    )
                    .is_ok(),
                s.said(),
            )
        },
    );

    stop.store(true, Ordering::Relaxed);
    steer.join().unwrap();
    assert!(asked.load(Ordering::Relaxed) > 20);
    assert_eq!(
        failed.load(Ordering::Relaxed),
        0,
        "requests failed during the reloads ({} asked)",
        asked.load(Ordering::Relaxed)
    );
    let _ = c.close();
}
