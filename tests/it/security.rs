//! Access control and TLS, through real `natmo serve` and `natmo query` processes: the ACL
//! example of `examples/zenoh/` as it is (a read-only client and an operator), and TLS with
//! a certificate authority and a server certificate this test makes (rcgen). User/password
//! authentication is tested in `bus_cluster.rs`.

use std::path::Path;

use rcgen::{
    BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa, Issuer, KeyPair,
    KeyUsagePurpose,
};

use crate::common::cluster::{Scratch, Serve, query, tcp};
use crate::common::{Run, free_port, root};

const NAV: &str = r#"{"q":[-7.5,1.5]}"#;

/// A query expected to be answered: a generous timeout, since a load certifies a world on a
/// machine the other tests share.
fn ask(cwd: &Path, key: &str, payload: &str, endpoint: &str, config: &str) -> Run {
    ask_within(cwd, key, payload, endpoint, config, "60")
}

/// A query expected to go unanswered: it waits out its whole timeout, so a short one.
fn ask_refused(cwd: &Path, key: &str, payload: &str, endpoint: &str, config: &str) -> Run {
    ask_within(cwd, key, payload, endpoint, config, "3")
}

fn ask_within(
    cwd: &Path,
    key: &str,
    payload: &str,
    endpoint: &str,
    config: &str,
    secs: &str,
) -> Run {
    query(
        cwd,
        &[
            key,
            payload,
            "--connect",
            endpoint,
            "--config",
            config,
            "--timeout",
            secs,
        ],
    )
}

#[test]
fn acl_example_a_reader_evaluates_but_cannot_load_an_operator_can() {
    let worlds = Scratch::worlds(&["me570"]);
    let robots = Scratch::new("robots");
    for f in ["rr.urdf", "rr.arm.toml", "mst2011.satellite.toml"] {
        std::fs::copy(root().join("robots").join(f), robots.path().join(f)).unwrap();
    }
    let endpoint = tcp(free_port());
    let _server = Serve::start(
        "acl",
        root(),
        &[
            "--config".into(),
            "examples/zenoh/server-acl.json5".into(),
            "--allow-load".into(),
            "--listen".into(),
            endpoint.clone(),
            "--worlds".into(),
            worlds.arg(),
            "--robots".into(),
            robots.arg(),
        ],
    );
    let reader = "examples/zenoh/client-reader.json5";
    let operator = "examples/zenoh/client-operator.json5";
    let world = std::fs::read_to_string(root().join("worlds/me570.toml")).unwrap();

    // The reader: evaluations and descriptions answer.
    let r = ask(root(), "natmo/nav/me570", NAV, &endpoint, reader);
    assert_eq!(r.code, Some(0), "reader nav: {r:?}");
    assert!(r.stdout.contains("\"phi\""), "{r:?}");
    let r = ask(root(), "natmo/info", "{}", &endpoint, reader);
    assert_eq!(r.code, Some(0), "reader info: {r:?}");
    let r = ask(
        root(),
        "natmo/arm/rr",
        r#"{"q":[0.3,-0.5],"dq":[0,0],"target":[0.9,0.7,0]}"#,
        &endpoint,
        reader,
    );
    assert_eq!(r.code, Some(0), "reader arm: {r:?}");
    assert!(r.stdout.contains("\"tau\""), "{r:?}");
    let r = ask(
        root(),
        "natmo/attitude/mst2011",
        r#"{"quat":[1,0,0,0],"omega":[0,0,0.1]}"#,
        &endpoint,
        reader,
    );
    assert_eq!(r.code, Some(0), "reader attitude: {r:?}");
    assert!(r.stdout.contains("\"torque\""), "{r:?}");
    let urdf = std::fs::read_to_string(root().join("robots/rr.urdf")).unwrap();
    let robot_load = serde_json::json!({ "urdf": urdf }).to_string();
    let r = ask_refused(
        root(),
        "natmo/load/robot/copy",
        &robot_load,
        &endpoint,
        reader,
    );
    assert_eq!(r.code, Some(2), "reader robot load: {r:?}");
    assert!(
        r.stdout.trim().is_empty(),
        "reader robot load got a reply: {r:?}"
    );

    // Its load is dropped by the server: no reply, exit 2, nothing served.
    let r = ask_refused(root(), "natmo/load/world/copy", &world, &endpoint, reader);
    assert_eq!(r.code, Some(2), "reader load: {r:?}");
    assert!(r.stdout.trim().is_empty(), "reader load got a reply: {r:?}");
    let r = ask(root(), "natmo/nav/copy", NAV, &endpoint, reader);
    assert_eq!(r.code, Some(2), "{r:?}");
    assert!(r.stderr.contains("not_found"), "{r:?}");

    // The operator loads; then the reader can use the new world.
    let r = ask(root(), "natmo/load/world/copy", &world, &endpoint, operator);
    assert_eq!(r.code, Some(0), "operator load: {r:?}");
    assert!(r.stdout.contains("\"certified\":true"), "{r:?}");
    let r = ask(root(), "natmo/nav/copy", NAV, &endpoint, reader);
    assert_eq!(r.code, Some(0), "reader nav on the loaded world: {r:?}");
    let r = ask(
        root(),
        "natmo/load/robot/copy",
        &robot_load,
        &endpoint,
        operator,
    );
    assert_eq!(r.code, Some(0), "operator robot load: {r:?}");

    // Neither name nor password from the dictionary: no session at all.
    let r = query(
        root(),
        &["natmo/info", "--connect", &endpoint, "--timeout", "3"],
    );
    assert_eq!(r.code, Some(2), "anonymous: {r:?}");
    assert!(r.stdout.trim().is_empty(), "{r:?}");
}

/// A CA and a server certificate for `localhost` and 127.0.0.1 signed by it, written to
/// `dir` as ca.pem, server.pem, server.key; and a second, unrelated CA as other-ca.pem.
fn certificates(dir: &Path) {
    let ca_key = KeyPair::generate().unwrap();
    let mut ca = CertificateParams::new(Vec::<String>::new()).unwrap();
    ca.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    ca.distinguished_name
        .push(DnType::CommonName, "natmo test CA");
    ca.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign];
    let ca_cert = ca.self_signed(&ca_key).unwrap();
    let issuer = Issuer::new(ca, ca_key);

    let key = KeyPair::generate().unwrap();
    let mut server =
        CertificateParams::new(vec!["localhost".to_string(), "127.0.0.1".to_string()]).unwrap();
    server
        .distinguished_name
        .push(DnType::CommonName, "localhost");
    server.key_usages = vec![
        KeyUsagePurpose::DigitalSignature,
        KeyUsagePurpose::KeyEncipherment,
    ];
    server.extended_key_usages = vec![ExtendedKeyUsagePurpose::ServerAuth];
    let cert = server.signed_by(&key, &issuer).unwrap();

    let other_key = KeyPair::generate().unwrap();
    let mut other = CertificateParams::new(Vec::<String>::new()).unwrap();
    other.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    other
        .distinguished_name
        .push(DnType::CommonName, "someone else's CA");
    let other_cert = other.self_signed(&other_key).unwrap();

    std::fs::write(dir.join("ca.pem"), ca_cert.pem()).unwrap();
    std::fs::write(dir.join("server.pem"), cert.pem()).unwrap();
    std::fs::write(dir.join("server.key"), key.serialize_pem()).unwrap();
    std::fs::write(dir.join("other-ca.pem"), other_cert.pem()).unwrap();
}

#[test]
fn tls_with_generated_certificates() {
    let dir = Scratch::new("tls");
    let worlds = Scratch::worlds(&["me570"]);
    let empty = Scratch::new("empty");
    let d = dir.path();
    certificates(d);
    // The example configs, with the certificate paths pointed at this test's folder.
    let server_cfg = std::fs::read_to_string(root().join("examples/zenoh/server-tls.json5"))
        .unwrap()
        .replace("examples/zenoh/certs/", "");
    let client_cfg = std::fs::read_to_string(root().join("examples/zenoh/client-tls.json5"))
        .unwrap()
        .replace("examples/zenoh/certs/", "");
    assert!(server_cfg.contains("\"server.pem\"") && client_cfg.contains("\"ca.pem\""));
    std::fs::write(d.join("server.json5"), &server_cfg).unwrap();
    std::fs::write(d.join("client.json5"), &client_cfg).unwrap();
    std::fs::write(
        d.join("wrong-ca.json5"),
        client_cfg.replace("\"ca.pem\"", "\"other-ca.pem\""),
    )
    .unwrap();
    let port = free_port();
    let endpoint = format!("tls/localhost:{port}");
    let _server = Serve::start(
        "tls",
        d,
        &[
            "--config".into(),
            "server.json5".into(),
            "--listen".into(),
            format!("tls/127.0.0.1:{port}"),
            "--worlds".into(),
            worlds.arg(),
            "--robots".into(),
            empty.arg(),
        ],
    );
    let r = ask(d, "natmo/nav/me570", NAV, &endpoint, "client.json5");
    assert_eq!(r.code, Some(0), "TLS client: {r:?}");
    assert!(r.stdout.contains("\"phi\""), "{r:?}");

    // A client that trusts another CA, and one that speaks plain TCP to the TLS port: no
    // session.
    let r = ask_refused(d, "natmo/nav/me570", NAV, &endpoint, "wrong-ca.json5");
    assert_eq!(r.code, Some(2), "wrong CA: {r:?}");
    assert!(r.stdout.trim().is_empty(), "{r:?}");
    let r = query(
        d,
        &[
            "natmo/nav/me570",
            NAV,
            "--connect",
            &tcp(port),
            "--timeout",
            "3",
        ],
    );
    assert_eq!(r.code, Some(2), "plain TCP on the TLS port: {r:?}");
    assert!(r.stdout.trim().is_empty(), "{r:?}");
}
