//! Robots at uniformly random free places (at the start and, with `respawn`, between
//! evaluations).

use rand::RngExt;

use super::{Drive, World};
use crate::SimError;

/// Placement attempts per robot before giving up.
const PLACEMENT_ATTEMPTS: usize = 10_000;

impl World {
    /// Put every robot at a uniformly random free place with a random heading.
    pub fn place_robots(&mut self) -> Result<(), SimError> {
        let r = self.config.geometry.body_radius_m;
        let gap = self.config.placement_clearance_m;
        let (w, h) = (self.config.arena.width_m, self.config.arena.height_m);
        let lo = r + gap;
        if w - lo <= lo || h - lo <= lo {
            return Err(SimError::Placement {
                robots: self.robot_count(),
                attempts: 0,
            });
        }
        let min_d = 2.0 * r + gap;
        let min_d2 = min_d.powi(2);
        // Large swarms check a new place against the robots placed in nearby cells only;
        // the answer is the same as against all of them.
        let mut placed_grid = (self.robot_count() >= self.grid_min_points)
            .then(|| PlacementGrid::new(w, h, min_d, self.robot_count()));
        for i in 0..self.robot_count() {
            let mut placed = false;
            for _ in 0..PLACEMENT_ATTEMPTS {
                let x = self.rng.random_range(lo..w - lo);
                let y = self.rng.random_range(lo..h - lo);
                let clear_of =
                    |j: usize| (self.x[j] - x).powi(2) + (self.y[j] - y).powi(2) >= min_d2;
                let free = match &placed_grid {
                    Some(grid) => grid.all_near(x, y, clear_of),
                    None => (0..i).all(clear_of),
                };
                if free {
                    self.x[i] = x;
                    self.y[i] = y;
                    if let Some(grid) = &mut placed_grid {
                        grid.insert(i, x, y);
                    }
                    self.heading[i] = self
                        .rng
                        .random_range(-std::f64::consts::PI..std::f64::consts::PI);
                    self.heading_dir[i] = (self.heading[i].cos(), self.heading[i].sin());
                    placed = true;
                    break;
                }
            }
            if !placed {
                return Err(SimError::Placement {
                    robots: self.robot_count(),
                    attempts: PLACEMENT_ATTEMPTS,
                });
            }
        }
        self.drives.fill(Drive::stopped(&self.config.geometry));
        self.sense();
        Ok(())
    }
}

/// Robots placed so far, binned into cells at least as wide as the distance two robots must
/// keep at placement, so a new place is checked against the 3 × 3 cells around it.
/// Cells are linked lists (`head` per cell, `next` per robot), filled as robots are placed.
struct PlacementGrid {
    inv_cell_m: f64,
    cols: usize,
    rows: usize,
    head: Vec<u32>,
    next: Vec<u32>,
}

impl PlacementGrid {
    const EMPTY: u32 = u32::MAX;
    /// At most this many cells along a side (a larger cell only means more candidates).
    const MAX_CELLS_PER_SIDE: usize = 256;

    fn new(width_m: f64, height_m: f64, min_distance_m: f64, robots: usize) -> Self {
        let cell_m = min_distance_m.max(width_m.max(height_m) / Self::MAX_CELLS_PER_SIDE as f64);
        let count = |len: f64| ((len / cell_m).ceil() as usize).clamp(1, Self::MAX_CELLS_PER_SIDE);
        let (cols, rows) = (count(width_m), count(height_m));
        Self {
            inv_cell_m: 1.0 / cell_m,
            cols,
            rows,
            head: vec![Self::EMPTY; cols * rows],
            next: vec![Self::EMPTY; robots],
        }
    }

    fn cell(&self, x: f64, y: f64) -> (usize, usize) {
        (
            ((x * self.inv_cell_m) as usize).min(self.cols - 1),
            ((y * self.inv_cell_m) as usize).min(self.rows - 1),
        )
    }

    fn insert(&mut self, i: usize, x: f64, y: f64) {
        let (c, r) = self.cell(x, y);
        let cell = r * self.cols + c;
        self.next[i] = self.head[cell];
        self.head[cell] = i as u32;
    }

    /// Whether `clear_of(j)` holds for every placed robot `j` in the 3 × 3 cells around
    /// `(x, y)` (every robot that could be closer than a cell).
    fn all_near(&self, x: f64, y: f64, mut clear_of: impl FnMut(usize) -> bool) -> bool {
        let (c, r) = self.cell(x, y);
        for row in r.saturating_sub(1)..=(r + 1).min(self.rows - 1) {
            for col in c.saturating_sub(1)..=(c + 1).min(self.cols - 1) {
                let mut j = self.head[row * self.cols + col];
                while j != Self::EMPTY {
                    if !clear_of(j as usize) {
                        return false;
                    }
                    j = self.next[j as usize];
                }
            }
        }
        true
    }
}
