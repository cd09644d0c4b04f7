//! Contacts: robot–robot pairs from the broad phase and robot–wall, penetration removed by
//! position projection (rapier2d's parry computes the contacts).

use rapier2d::parry::{math::Pose, query};

use super::{BROAD_PHASE_MARGIN_M, World};

impl World {
    pub(super) fn resolve_contacts(&mut self) {
        let r = self.config.geometry.body_radius_m;
        let touch2 = (2.0 * r + BROAD_PHASE_MARGIN_M).powi(2);
        let tolerance = self.config.contacts.tolerance_m;
        for _ in 0..self.config.contacts.max_iterations.max(1) {
            let mut worst = 0.0f64;
            for &(a, b) in self.broad_phase.pairs() {
                let (a, b) = (a as usize, b as usize);
                let (dx, dy) = (self.x[b] - self.x[a], self.y[b] - self.y[a]);
                if dx * dx + dy * dy >= touch2 {
                    continue;
                }
                // Relative pose of b seen from a, in f32 around a, so precision does not
                // depend on where in the arena the pair is.
                let pos12 = Pose::translation(dx as f32, dy as f32);
                let Some(contact) =
                    query::contact::contact_ball_ball(&pos12, &self.body, &self.body, 0.0)
                else {
                    continue;
                };
                let depth = -(contact.dist as f64);
                if depth <= 0.0 {
                    continue;
                }
                worst = worst.max(depth);
                let (nx, ny) = (contact.normal1.x as f64, contact.normal1.y as f64);
                let half = 0.5 * depth;
                self.x[a] -= nx * half;
                self.y[a] -= ny * half;
                self.x[b] += nx * half;
                self.y[b] += ny * half;
            }
            worst = worst.max(self.resolve_walls());
            if worst <= tolerance {
                break;
            }
        }
    }

    /// Push robots out of the walls; returns the deepest penetration found.
    fn resolve_walls(&mut self) -> f64 {
        let r = self.config.geometry.body_radius_m;
        let (w, h) = (self.config.arena.width_m, self.config.arena.height_m);
        let mut worst = 0.0f64;
        for i in 0..self.robot_count() {
            let (x, y) = (self.x[i], self.y[i]);
            if x > r && x < w - r && y > r && y < h - r {
                continue;
            }
            let ball_pose = Pose::translation(x as f32, y as f32);
            for (wall_pose, wall) in &self.walls {
                let Ok(Some(contact)) =
                    query::contact(&ball_pose, &self.body, wall_pose, wall, 0.0)
                else {
                    continue;
                };
                let depth = -(contact.dist as f64);
                if depth > 0.0 {
                    worst = worst.max(depth);
                    self.x[i] -= contact.normal1.x as f64 * depth;
                    self.y[i] -= contact.normal1.y as f64 * depth;
                }
            }
            // parry works in f32: make the wall exact in f64.
            self.x[i] = self.x[i].clamp(r, w - r);
            self.y[i] = self.y[i].clamp(r, h - r);
        }
        worst
    }
}
