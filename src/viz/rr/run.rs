//! A run of the point robot in Rerun, as it goes: an [`Observer`] of the simulation.
//!
//! Paths under a root, as for worlds:
//!
//! | path | archetype | timeline |
//! | --- | --- | --- |
//! | `runs` | `Transform3D` | static, planar worlds: north up in a 2-D view ([`north_up`]) |
//! | `runs/{i}/robot` | `Points2D` (planar), `Points3D` (3-D) | `sim_time`, `step` |
//! | `runs/{i}/path` | `LineStrips2D` (planar), `LineStrips3D` (3-D) | static, at the end |
//! | `plots/phi/run{i}`, `plots/energy/run{i}`, `plots/energy/kp{i}`, `plots/speed/run{i}`, `plots/clearance/run{i}` | `Scalars` | `sim_time`, `step` |
//! | `model/runs/{i}/robot`, `model/runs/{i}/path` | as above | star worlds: the run pushed through `h_λ` |
//!
//! `energy` is `½|q̇|² + K_p φ`, which the law keeps below `kp` (the boundary value) for a
//! start at rest. Samples are logged at most every [`RunLogger::every_s`] of simulated time.

use super::{RecordingStream, log, log_static, north_up, p3, points, strips};
use crate::nav::PurgingMap;
use crate::sim::{Observer, Sample};

/// Logs one run (see the module docs).
pub struct RunLogger<'a, const D: usize> {
    rec: &'a RecordingStream,
    root: String,
    id: String,
    kp: f64,
    map: Option<&'a PurgingMap<D>>,
    /// Smallest interval between logged samples, s of simulated time.
    pub every_s: f64,
    last: f64,
    path: Vec<[f32; 3]>,
    model_path: Vec<[f32; 3]>,
    size: f32,
}

impl<'a, const D: usize> RunLogger<'a, D> {
    /// A logger of run `id` under `root` (as for [`super::world::log_world`]) with gains `kp`
    /// (for the energy level); `map` pushes the run into the model world of a star world;
    /// `size` scales the robot's marker.
    pub fn new(
        rec: &'a RecordingStream,
        root: &str,
        id: &str,
        kp: f64,
        map: Option<&'a PurgingMap<D>>,
        size: f64,
    ) -> Self {
        let names = [
            ("phi/run", "φ"),
            ("energy/run", "½|q̇|² + K_p φ"),
            ("energy/kp", "K_p (never reached)"),
            ("speed/run", "|q̇|"),
            ("clearance/run", "clearance"),
        ];
        if D == 2 {
            north_up(rec, &format!("{root}runs"));
        }
        for (k, label) in names {
            log_static(
                rec,
                &format!("{root}plots/{k}{id}"),
                &rerun::SeriesLines::new().with_names([format!("{label}, run {id}")]),
            );
        }
        RunLogger {
            rec,
            root: root.to_string(),
            id: id.to_string(),
            kp,
            map,
            every_s: 0.05,
            last: f64::NEG_INFINITY,
            path: Vec::new(),
            model_path: Vec::new(),
            size: (0.01 * size) as f32,
        }
    }

    /// Log the whole path, statically (call once the run is over).
    pub fn finish(self) {
        let (root, id) = (&self.root, &self.id);
        log_static(
            self.rec,
            &format!("{root}runs/{id}/path"),
            &strips(D == 2, [self.path]).with_colors([rerun::Color::from_rgb(30, 150, 60)]),
        );
        if self.map.is_some() {
            log_static(
                self.rec,
                &format!("{root}model/runs/{id}/path"),
                &strips(D == 2, [self.model_path])
                    .with_colors([rerun::Color::from_rgb(30, 150, 60)]),
            );
        }
    }
}

impl<const D: usize> Observer<D> for RunLogger<'_, D> {
    fn observe(&mut self, s: &Sample<D>) {
        let p = p3(&s.q);
        self.path.push(p);
        let mapped = self.map.and_then(|m| m.map(&s.q));
        if let Some(h) = mapped {
            self.model_path.push(p3(&h));
        }
        if s.t - self.last < self.every_s {
            return;
        }
        self.last = s.t;
        let rec = self.rec;
        let (root, id) = (&self.root, &self.id);
        rec.set_duration_secs("sim_time", s.t);
        rec.set_time_sequence("step", s.step as i64);
        log(
            rec,
            &format!("{root}runs/{id}/robot"),
            &points(D == 2, [p])
                .with_radius(self.size)
                .with_colors([rerun::Color::from_rgb(30, 150, 60)]),
        );
        if let Some(h) = mapped {
            log(
                rec,
                &format!("{root}model/runs/{id}/robot"),
                &points(D == 2, [p3(&h)])
                    .with_radius(self.size)
                    .with_colors([rerun::Color::from_rgb(30, 150, 60)]),
            );
        }
        let v2: f64 = s.dq.iter().map(|v| v * v).sum();
        for (k, x) in [
            ("phi/run", s.phi),
            ("energy/run", 0.5 * v2 + self.kp * s.phi),
            ("energy/kp", self.kp),
            ("speed/run", v2.sqrt()),
            ("clearance/run", s.clearance),
        ] {
            log(
                rec,
                &format!("{root}plots/{k}{id}"),
                &rerun::Scalars::single(x),
            );
        }
    }
}
