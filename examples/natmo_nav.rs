//! A client simulator: a unit point mass integrated here (semi-implicit Euler at 1 kHz), the
//! control `u` asked of a natmo service at every step, until it reaches the world's
//! destination. Start `natmo serve` (or the `natmo_serve` example) first.
//!
//! ```sh
//! cargo run --release --example natmo_nav -- --connect tcp/127.0.0.1:7447 --world star_boxes
//! ```

use natmo::bus::Client;
use natmo::service::nav::NavRequest;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = common::Args::parse();
    let client = Client::connect(&args.endpoint)?;
    let world = client.world(&args.world)?;
    let goal = world.destination.clone();
    // A start in free space: the first point of a spiral the service does not refuse.
    let mut q: Vec<f64> = (0..200)
        .map(|i| {
            let t = i as f64 * 0.37;
            let r = 0.9 * world.workspace.rho * (1.0 - i as f64 / 250.0);
            let mut p = vec![r * t.cos(), r * t.sin()];
            p.resize(world.dim, 0.0);
            p
        })
        .find(|p| {
            client
                .nav(
                    &args.world,
                    &NavRequest {
                        q: p.clone(),
                        ..Default::default()
                    },
                )
                .is_ok()
        })
        .ok_or("no free start found")?;
    let mut dq = vec![0.0; world.dim];
    let dt = 1e-3;
    let (mut t, mut steps) = (0.0, 0usize);
    let dist = |q: &[f64]| {
        q.iter()
            .zip(&goal)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    println!("start {:?}, goal {:?}", q, goal);
    while dist(&q) > 1e-2 && t < 120.0 {
        let r = client.nav(
            &args.world,
            &NavRequest {
                q: q.clone(),
                dq: Some(dq.clone()),
                ..Default::default()
            },
        )?;
        for i in 0..world.dim {
            dq[i] += dt * r.u[i];
            q[i] += dt * dq[i];
        }
        t += dt;
        steps += 1;
        if steps % 2000 == 0 {
            println!(
                "t = {t:6.2} s  phi = {:.4}  |q - goal| = {:.4}",
                r.phi,
                dist(&q)
            );
        }
    }
    let reached = dist(&q) <= 1e-2;
    println!(
        "reached {reached} in {t:.2} s ({steps} queries), |q - goal| = {:.2e}",
        dist(&q)
    );
    client.close()?;
    std::process::exit(if reached { 0 } else { 1 });
}

mod common;
