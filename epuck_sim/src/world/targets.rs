//! Emitting targets: placed uniformly at random, found when a robot comes within reach,
//! then moved (§4.1); indexed in a grid when there are many.

use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::{NEAR, World};
use crate::SimError;
use crate::grid::CellGrid;
use epuck_interfaces::config::ConfigError;

/// An emitting target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Target {
    pub x_m: f64,
    pub y_m: f64,
    /// Emission power P_j.
    pub power: f64,
}

impl World {
    /// Replace all targets by `count` targets of power `power` at uniformly random places
    /// (a scenario phase change, §5).
    pub fn set_targets(&mut self, count: usize, power: f64) -> Result<(), SimError> {
        if !(power.is_finite() && power >= 0.0) {
            return Err(ConfigError::invalid(
                "scenario.phases.power",
                format!("must be finite and >= 0, got {power}"),
            )
            .into());
        }
        self.targets.clear();
        for _ in 0..count {
            let (x_m, y_m) = self.random_target_place();
            self.targets.push(Target { x_m, y_m, power });
        }
        self.rebuild_target_grid();
        self.sense();
        Ok(())
    }

    fn random_target_place(&mut self) -> (f64, f64) {
        let x = self.rng.random::<f64>() * self.config.arena.width_m;
        let y = self.rng.random::<f64>() * self.config.arena.height_m;
        (x, y)
    }

    /// A target is found when a robot comes within the found radius (of its centre or its
    /// edge, `found_measured_from`); it is counted and moved to a uniformly random new place
    /// (§4.1).
    pub(super) fn find_targets(&mut self) {
        let found2 = self
            .config
            .emission
            .found_distance_m(self.config.geometry.body_radius_m)
            .powi(2);
        if self.target_grid.is_some() {
            return self.find_targets_in_grid(found2);
        }
        for i in 0..self.robot_count() {
            let (x, y) = (self.x[i], self.y[i]);
            for t in 0..self.targets.len() {
                let target = self.targets[t];
                if (x - target.x_m).powi(2) + (y - target.y_m).powi(2) < found2 {
                    self.targets_found += 1;
                    let (x_m, y_m) = self.random_target_place();
                    self.targets[t] = Target { x_m, y_m, ..target };
                }
            }
        }
    }

    /// Robot `i` finds target `t` if it is within the found distance (`found2`, squared):
    /// counted, and moved at once, so the next robot sees it in its new place (the scan in
    /// [`Self::find_targets`] does the same inline).
    fn find_target(&mut self, i: usize, t: usize, found2: f64) -> bool {
        let target = self.targets[t];
        let found = (self.x[i] - target.x_m).powi(2) + (self.y[i] - target.y_m).powi(2) < found2;
        if found {
            self.targets_found += 1;
            let (x_m, y_m) = self.random_target_place();
            self.targets[t] = Target { x_m, y_m, ..target };
        }
        found
    }

    /// [`Self::find_targets`] with the targets near each robot taken from the grid, in
    /// ascending index as the scan takes them, so the same robots find the same targets
    /// and the random stream is drawn in the same order.
    fn find_targets_in_grid(&mut self, found2: f64) {
        let reach = found2.sqrt();
        let mut near = NEAR.take();
        for i in 0..self.robot_count() {
            near.clear();
            if let Some(grid) = &self.target_grid {
                grid.for_each_near(self.x[i], self.y[i], reach, |t| near.push(t as u32));
            }
            near.sort_unstable();
            for &t in &near {
                if self.find_target(i, t as usize, found2) {
                    self.rebuild_target_grid();
                }
            }
        }
        NEAR.set(near);
    }

    /// Index the targets in a grid when there are enough of them to pay for it, and always
    /// with a sensing range (whose sum then runs in the grid's order, whatever the count).
    pub(super) fn rebuild_target_grid(&mut self) {
        let range = self.config.emission.sensing_range_m;
        if self.targets.len() < self.grid_min_points && range.is_none() {
            self.target_grid = None;
            return;
        }
        let (w, h) = (self.config.arena.width_m, self.config.arena.height_m);
        // Cells of at least twice the found distance, at most 64 a side: finding covers 2 × 2
        // cells, and a rebuild (after every find) clears at most 4096 cells. With a sensing
        // range, half the range: its sum covers 5 × 5 cells.
        let found = self
            .config
            .emission
            .found_distance_m(self.config.geometry.body_radius_m);
        let cell_m = match range {
            Some(range) => (0.5 * range).max(2.0 * found),
            None => (2.0 * found).max(w.max(h) / 64.0),
        };
        let grid = self
            .target_grid
            .get_or_insert_with(|| CellGrid::new(w, h, cell_m));
        let targets = &self.targets;
        grid.rebuild(targets.len(), |t| (targets[t].x_m, targets[t].y_m));
    }
}
