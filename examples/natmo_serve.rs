//! A natmo service in a few lines: certify the bundled worlds, serve them with the arms and
//! satellites on Zenoh until Ctrl-C. The client is `natmo_nav.rs`.
//!
//! ```sh
//! cargo run --release --example natmo_serve -- --listen tcp/127.0.0.1:7447
//! ```

use std::sync::Arc;

use natmo::bus::{BusConfig, Server};
use natmo::certify::cache::CertCache;
use natmo::service::{Catalog, CatalogOptions};

#[tokio::main(flavor = "multi_thread")]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = common::Args::parse();
    // Certificates are cached on disk (~/.cache/natmo): a restart serves within a second.
    let catalog = Arc::new(Catalog::new(CatalogOptions {
        cache: CertCache::new(CertCache::default_dir()),
        ..Default::default()
    }));
    let report = catalog.load_folders("worlds".as_ref(), "robots".as_ref(), &|l| eprintln!("{l}"));
    for s in &report.skipped {
        eprintln!("skipped: {s}");
    }
    let config = BusConfig {
        listen: vec![args.endpoint.clone()],
        ..Default::default()
    }
    .zenoh(&[])?;
    let server = Server::start(catalog, config, false).await?;
    eprintln!("serving on {} as {}", args.endpoint, server.instance());
    tokio::signal::ctrl_c().await?;
    server.close().await?;
    Ok(())
}

mod common;
