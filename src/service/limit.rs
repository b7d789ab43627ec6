//! The per-client request rate limit (`natmo serve --rate-limit N`).
//!
//! Every client has a budget of `N` requests per second, a token bucket that holds at most
//! one second's worth (`N` requests may come at once, then `N` per second on average). A
//! client is known by the name it gives in its queries' attachment (`Client::with_name`,
//! the Python client's `name=`): named clients have a budget each; unnamed ones share one
//! budget per key. A request over budget is answered at once with a `bad_request` that names
//! the limit, and costs the service nothing more; every other client keeps its own budget.

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use super::ServiceError;

/// The default budget, requests per second per client: far above a 1 kHz control loop, far
/// below what a runaway loop sends.
pub const DEFAULT_RATE: f64 = 10_000.0;

/// Budgets idle this long are forgotten (they would be full again anyway).
const IDLE: Duration = Duration::from_secs(10);

#[derive(Clone, Copy, Debug)]
struct Bucket {
    tokens: f64,
    at: Instant,
}

/// Budgets by client.
#[derive(Debug)]
pub struct RateLimiter {
    rate: f64,
    buckets: Mutex<HashMap<String, Bucket>>,
    last_sweep: Mutex<Instant>,
}

impl RateLimiter {
    /// `rate` requests per second per client; 0 (or less) turns the limit off.
    pub fn new(rate: f64) -> RateLimiter {
        RateLimiter {
            rate: if rate.is_finite() { rate.max(0.0) } else { 0.0 },
            buckets: Mutex::new(HashMap::new()),
            last_sweep: Mutex::new(Instant::now()),
        }
    }

    /// The budget, requests per second (0: no limit).
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// Take one request from the budget of `client` (or, unnamed, of `key`) at `now`.
    pub fn admit(&self, client: Option<&str>, key: &str, now: Instant) -> Result<(), ServiceError> {
        if self.rate <= 0.0 {
            return Ok(());
        }
        let id = match client {
            Some(c) => format!("client {c:?}"),
            None => format!("unnamed clients of {key}"),
        };
        let Ok(mut b) = self.buckets.lock() else {
            return Ok(());
        };
        self.sweep(&mut b, now);
        let bucket = b.entry(id.clone()).or_insert(Bucket {
            tokens: self.rate,
            at: now,
        });
        let dt = now.saturating_duration_since(bucket.at).as_secs_f64();
        bucket.tokens = (bucket.tokens + dt * self.rate).min(self.rate);
        bucket.at = now;
        if bucket.tokens >= 1.0 {
            bucket.tokens -= 1.0;
            Ok(())
        } else {
            Err(ServiceError::bad(format!(
                "rate limit: {id} sent more than {} requests per second (natmo serve --rate-limit); \
                 slow down or batch requests{}",
                self.rate,
                if client.is_none() {
                    ", or name the client to get a budget of its own"
                } else {
                    ""
                }
            )))
        }
    }

    /// Forget idle budgets, at most once per `IDLE`, so that many names cannot grow the map.
    fn sweep(&self, b: &mut HashMap<String, Bucket>, now: Instant) {
        let Ok(mut last) = self.last_sweep.lock() else {
            return;
        };
        if now.saturating_duration_since(*last) < IDLE {
            return;
        }
        *last = now;
        b.retain(|_, v| now.saturating_duration_since(v.at) < IDLE);
    }

    /// Budgets held now (for tests).
    pub fn budgets(&self) -> usize {
        self.buckets.lock().map(|b| b.len()).unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_burst_of_one_second_then_the_rate() {
        let l = RateLimiter::new(100.0);
        let t0 = Instant::now();
        for _ in 0..100 {
            l.admit(Some("a"), "k", t0).unwrap();
        }
        let e = l.admit(Some("a"), "k", t0).unwrap_err();
        assert!(
            e.error.contains("100 requests per second") && e.error.contains("\"a\""),
            "{e:?}"
        );
        assert_eq!(e.kind, super::super::ErrorKind::BadRequest);
        // Another client has its own budget; unnamed ones share one per key.
        l.admit(Some("b"), "k", t0).unwrap();
        for _ in 0..100 {
            l.admit(None, "k1", t0).unwrap();
        }
        assert!(
            l.admit(None, "k1", t0)
                .unwrap_err()
                .error
                .contains("name the client")
        );
        l.admit(None, "k2", t0).unwrap();
        // 50 ms later, five more.
        let t1 = t0 + Duration::from_millis(50);
        for _ in 0..5 {
            l.admit(Some("a"), "k", t1).unwrap();
        }
        assert!(l.admit(Some("a"), "k", t1).is_err());
        // Idle budgets are forgotten.
        let t2 = t0 + IDLE * 2;
        l.admit(Some("c"), "k", t2).unwrap();
        assert_eq!(l.budgets(), 1);
    }

    #[test]
    fn zero_is_no_limit() {
        let l = RateLimiter::new(0.0);
        let t0 = Instant::now();
        for _ in 0..100_000 {
            l.admit(Some("a"), "k", t0).unwrap();
        }
        assert_eq!(RateLimiter::new(f64::NAN).rate(), 0.0);
    }
}
