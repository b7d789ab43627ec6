//! The arguments both examples take (as Zenoh's own examples share theirs).

/// `--listen ENDPOINT` (the service) or `--connect ENDPOINT` (the client), and a world name.
pub struct Args {
    /// The endpoint.
    pub endpoint: String,
    /// The world (client only).
    pub world: String,
}

impl Args {
    /// Parse `std::env::args()`.
    pub fn parse() -> Args {
        let mut a = Args {
            endpoint: "tcp/127.0.0.1:7447".into(),
            world: "star_boxes".into(),
        };
        let mut it = std::env::args().skip(1);
        while let Some(flag) = it.next() {
            match (flag.as_str(), it.next()) {
                ("--listen" | "--connect", Some(v)) => a.endpoint = v,
                ("--world", Some(v)) => a.world = v,
                _ => {
                    eprintln!("usage: [--listen|--connect ENDPOINT] [--world NAME]");
                    std::process::exit(2);
                }
            }
        }
        a
    }
}
