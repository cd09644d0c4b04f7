//! Every robot's sensors sampled after a step: the emission intensity (§4.1) and the IR
//! proximity sensors.

use rand::RngExt;
use rand_distr::StandardNormal;

use super::World;
use epuck_interfaces::config::IntensityCap;
use epuck_interfaces::robot::{PROXIMITY_SENSORS, ReportedBest};

impl World {
    /// Sample every robot's intensity and proximity sensors.
    pub(super) fn sense(&mut self) {
        if let Some(grid) = &mut self.robot_grid {
            let (x, y) = (&self.x, &self.y);
            grid.rebuild(x.len(), |i| (x[i], y[i]));
        }
        let emission = &self.config.emission;
        let ranged = emission.sensing_range_m.zip(self.target_grid.as_ref());
        // Zipped rather than indexed: no bounds checks in the loop every robot runs every step.
        let places = self.x.iter().zip(&self.y);
        let readings = self.intensity.iter_mut().zip(self.best.iter_mut());
        for ((&x, &y), (intensity, best)) in places.zip(readings) {
            let noise: f64 = self.rng.sample(StandardNormal);
            let mut sum = (noise * emission.noise_sigma).abs();
            match ranged {
                // Only the targets within range, from the grid's cells around the robot.
                Some((range, grid)) => {
                    let targets = &self.targets;
                    grid.for_each_near(x, y, range, |t| {
                        let target = &targets[t];
                        let d2 = (x - target.x_m).powi(2) + (y - target.y_m).powi(2);
                        if d2 <= range * range {
                            sum += target.power / d2.max(f64::MIN_POSITIVE);
                        }
                    });
                }
                // §4.1: every target, in index order.
                None => {
                    for target in &self.targets {
                        let d2 = (x - target.x_m).powi(2) + (y - target.y_m).powi(2);
                        sum += target.power / d2.max(f64::MIN_POSITIVE);
                    }
                }
            }
            let sensed = match emission.cap_applies_to {
                IntensityCap::SensingAndFitness => sum.min(emission.max_intensity),
                // The fitness meter caps its samples itself.
                IntensityCap::FitnessOnly => sum,
            };
            *intensity = sensed;
            if sensed > best.intensity {
                *best = ReportedBest {
                    x_m: x,
                    y_m: y,
                    intensity: sensed,
                };
            }
        }
        self.sense_proximity();
    }

    /// IR proximity: a ray per sensor against walls and nearby robots; the nearest hit goes
    /// through the response table, with the table's relative Gaussian noise. A sensor that
    /// sees nothing reads the table's far value without noise (the e-puck's ambient level),
    /// which spares the noise draws of the ≈ 95 % of sensor readings that see nothing.
    fn sense_proximity(&mut self) {
        let g = &self.config.geometry;
        let range = self.config.proximity.range_m();
        let wall_reach = g.proximity_mount_radius_m + range;
        let (w, h) = (self.config.arena.width_m, self.config.arena.height_m);
        let r = g.body_radius_m;
        self.ray_hits.fill([f64::INFINITY; PROXIMITY_SENSORS]);
        let mut any = std::mem::take(&mut self.sees_something);
        any.clear();
        any.resize(self.x.len(), false);
        // Walls.
        #[allow(clippy::needless_range_loop)] // indexes five parallel arrays
        for i in 0..self.x.len() {
            let (x, y) = (self.x[i], self.y[i]);
            if x > wall_reach && x < w - wall_reach && y > wall_reach && y < h - wall_reach {
                continue;
            }
            let (c, s) = self.heading_dir[i];
            for (k, &(lc, ls)) in self.sensor_dirs.iter().enumerate() {
                let (dx, dy) = (c * lc - s * ls, s * lc + c * ls);
                let (ox, oy) = (
                    x + dx * g.proximity_mount_radius_m,
                    y + dy * g.proximity_mount_radius_m,
                );
                let mut t = f64::INFINITY;
                if dx < 0.0 {
                    t = t.min(-ox / dx);
                } else if dx > 0.0 {
                    t = t.min((w - ox) / dx);
                }
                if dy < 0.0 {
                    t = t.min(-oy / dy);
                } else if dy > 0.0 {
                    t = t.min((h - oy) / dy);
                }
                let t = t.max(0.0);
                if t <= range && t < self.ray_hits[i][k] {
                    self.ray_hits[i][k] = t;
                    any[i] = true;
                }
            }
        }
        // Other robots, from the broad phase's pairs. A ray that hits a body within range
        // hits it within `mount + range` of its robot's centre, so a pair farther apart
        // than that and a body radius has no hit to find: its 16 rays are skipped (the
        // margin, far above rounding, keeps every hit the rays would find).
        let mount = g.proximity_mount_radius_m;
        let reach = mount + range + r + RAY_MARGIN_M;
        let reach2 = reach * reach;
        let inside_reach2 = (mount + r + RAY_MARGIN_M).powi(2);
        let disc_reach2 = (r + RAY_MARGIN_M).powi(2);
        for &(a, b) in self.broad_phase.pairs() {
            let (a, b) = (a as usize, b as usize);
            let (pa, pb) = ((self.x[a], self.y[a]), (self.x[b], self.y[b]));
            if (pb.0 - pa.0).powi(2) + (pb.1 - pa.1).powi(2) > reach2 {
                continue;
            }
            for (me, (mx, my), (cx, cy)) in [(a, pa, pb), (b, pb, pa)] {
                let (c, s) = self.heading_dir[me];
                // The other centre in this robot's frame: a sensor's ray can only hit the
                // disc if it points at it (`along` past the mount) and passes within a
                // radius of its centre (`across`), or if it starts inside the disc. Rays
                // that fail both, by more than the margin, cannot hit; the others are
                // traced exactly as before, so every hit and its distance are unchanged.
                let (rx, ry) = (cx - mx, cy - my);
                let (qx, qy) = (c * rx + s * ry, c * ry - s * rx);
                let q2 = qx * qx + qy * qy;
                let may_start_inside = q2 <= inside_reach2;
                let hits = &mut self.ray_hits[me];
                for (k, &(lc, ls)) in self.sensor_dirs.iter().enumerate() {
                    let along = qx * lc + qy * ls;
                    let across = qx * ls - qy * lc;
                    let ahead = along > mount - RAY_MARGIN_M && across * across <= disc_reach2;
                    let inside =
                        may_start_inside && q2 - 2.0 * mount * along + mount * mount <= disc_reach2;
                    if !(ahead || inside) {
                        continue;
                    }
                    let (dx, dy) = (c * lc - s * ls, s * lc + c * ls);
                    let ox = mx + dx * mount;
                    let oy = my + dy * mount;
                    if let Some(t) = ray_disc(ox, oy, dx, dy, cx, cy, r)
                        && t <= range
                        && t < hits[k]
                    {
                        hits[k] = t;
                        any[me] = true;
                    }
                }
            }
        }
        let clear = self.config.proximity.clear_value();
        #[allow(clippy::needless_range_loop)] // indexes three parallel arrays
        for i in 0..self.x.len() {
            if !any[i] {
                self.proximity[i] = [clear; PROXIMITY_SENSORS];
                continue;
            }
            for k in 0..PROXIMITY_SENSORS {
                let t = self.ray_hits[i][k];
                self.proximity[i][k] = if t.is_finite() {
                    let (value, rel_noise) = self.config.proximity.response_at(t);
                    let z: f64 = self.rng.sample(StandardNormal);
                    (value * (1.0 + rel_noise * z)).max(0.0)
                } else {
                    clear
                };
            }
        }
        self.sees_something = any;
    }
}

/// Slack in the tests that skip IR rays (metres): far above the rounding of positions in
/// any arena (≈ 1e-14 m at 40 m), far below any distance a sensor resolves.
const RAY_MARGIN_M: f64 = 1e-9;

/// Distance along a unit ray from (ox, oy) to a disc, if it hits within the ray's forward
/// half; 0 when the origin is inside the disc.
pub(super) fn ray_disc(
    ox: f64,
    oy: f64,
    dx: f64,
    dy: f64,
    cx: f64,
    cy: f64,
    r: f64,
) -> Option<f64> {
    let (fx, fy) = (ox - cx, oy - cy);
    let c = fx * fx + fy * fy - r * r;
    if c <= 0.0 {
        return Some(0.0);
    }
    let b = fx * dx + fy * dy;
    if b >= 0.0 {
        return None;
    }
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    Some(-b - disc.sqrt())
}
