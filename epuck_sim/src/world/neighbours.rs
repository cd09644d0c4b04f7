//! The relative-localisation board (range, bearing and what neighbours share) and the view
//! a controller gets of its robot.

use super::{NEAR, World};
use epuck_interfaces::robot::{
    NeighbourReading, NeighbourSensor, Observation, ReportedBest, wrap_angle,
};

impl World {
    /// The view of one robot: what its sensors read.
    pub fn robot(&self, i: usize) -> RobotView<'_> {
        RobotView {
            world: self,
            index: i,
        }
    }

    /// Visit every other robot within `max_range_m` (and the board's hardware range) of
    /// robot `i`, with range, bearing relative to `i`'s heading, and its last intensity.
    pub fn for_each_neighbour(
        &self,
        i: usize,
        max_range_m: f64,
        visit: &mut dyn FnMut(NeighbourReading),
    ) {
        let range = max_range_m.min(self.config.range_and_bearing.range_m);
        if range.is_nan() || range < 0.0 {
            return;
        }
        let range2 = range * range;
        let (x, y) = (self.x[i], self.y[i]);
        let within = |j: usize| {
            let (dx, dy) = (self.x[j] - x, self.y[j] - y);
            let d2 = dx * dx + dy * dy;
            (j != i && d2 <= range2).then_some((dx, dy, d2))
        };
        let Some(grid) = &self.robot_grid else {
            for j in 0..self.x.len() {
                if let Some((dx, dy, d2)) = within(j) {
                    visit(self.reading(i, j, dx, dy, d2));
                }
            }
            return;
        };
        // The grid's candidates, visited in ascending index as the scan visits them.
        let mut near = NEAR.take();
        near.clear();
        grid.for_each_near(x, y, range, |j| {
            if within(j).is_some() {
                near.push(j as u32);
            }
        });
        near.sort_unstable();
        for &j in &near {
            if let Some((dx, dy, d2)) = within(j as usize) {
                visit(self.reading(i, j as usize, dx, dy, d2));
            }
        }
        NEAR.set(near);
    }

    /// [`NeighbourSensor::brightest_within`] for robot `i`, with the same choice as the
    /// trait's default (strictly highest intensity above `above_intensity`, first index on
    /// ties) but a bearing computed only for the winner.
    pub fn brightest_neighbour(
        &self,
        i: usize,
        max_range_m: f64,
        above_intensity: f64,
    ) -> Option<NeighbourReading> {
        let range = max_range_m.min(self.config.range_and_bearing.range_m);
        if range.is_nan() || range < 0.0 {
            return None;
        }
        let range2 = range * range;
        let (x, y) = (self.x[i], self.y[i]);
        let mut best: Option<(usize, f64)> = None;
        // Strictly brighter than the best so far, or as bright with a lower index: the
        // first of the brightest in index order, whatever order the candidates come in.
        let consider = |j: usize| {
            let shared = self.shared_intensity(j);
            let better = match best {
                None => shared > above_intensity,
                Some((k, b)) => shared > b || (shared == b && j < k),
            };
            if j != i && better {
                let (dx, dy) = (self.x[j] - x, self.y[j] - y);
                if dx * dx + dy * dy <= range2 {
                    best = Some((j, shared));
                }
            }
        };
        match &self.robot_grid {
            Some(grid) => grid.for_each_near(x, y, range, consider),
            None => (0..self.x.len()).for_each(consider),
        }
        best.map(|(j, _)| {
            let (dx, dy) = (self.x[j] - x, self.y[j] - y);
            self.reading(i, j, dx, dy, dx * dx + dy * dy)
        })
    }

    fn reading(&self, i: usize, j: usize, dx: f64, dy: f64, d2: f64) -> NeighbourReading {
        NeighbourReading {
            robot_id: j as u32,
            range_m: d2.sqrt(),
            bearing_rad: wrap_angle(dy.atan2(dx) - self.heading[i]),
            intensity: self.shared_intensity(j),
            best: self.best[j],
        }
    }

    /// What robot `i` reports as its best place since its evaluation began.
    pub fn reported_best(&self, i: usize) -> ReportedBest {
        self.best[i]
    }

    /// Robot `i`'s evaluation begins: its best place is where it is now, with the
    /// intensity it sensed last (what its controller sees at its first step). An index out
    /// of range is ignored.
    pub fn reset_best(&mut self, i: usize) {
        if let Some(best) = self.best.get_mut(i) {
            *best = ReportedBest {
                x_m: self.x[i],
                y_m: self.y[i],
                intensity: self.intensity[i],
            };
        }
    }

    /// Every robot's evaluation begins ([`Self::reset_best`] for each).
    pub fn reset_bests(&mut self) {
        for i in 0..self.best.len() {
            self.reset_best(i);
        }
    }

    /// What robot `j` shares over relative localisation: the value its controller set, or
    /// its latest sensed intensity (§3's "most recent perceived emission intensity").
    pub fn shared_intensity(&self, j: usize) -> f64 {
        self.shared[j].unwrap_or(self.intensity[j])
    }

    /// Set what robot `i` shares from now on (`None`, or a non-finite value: its latest
    /// sensed intensity). For controllers that share something else
    /// (`model.controller.shared_intensity`); an index out of range is ignored.
    pub fn set_shared_intensity(&mut self, i: usize, value: Option<f64>) {
        if let Some(slot) = self.shared.get_mut(i) {
            *slot = value.filter(|v| v.is_finite());
        }
    }
}

/// One robot of the world, seen through its sensors. Its relative-localisation board is a
/// [`NeighbourSensor`] answered lazily from the world.
#[derive(Clone, Copy)]
pub struct RobotView<'w> {
    world: &'w World,
    index: usize,
}

impl RobotView<'_> {
    pub fn index(&self) -> usize {
        self.index
    }

    /// Everything the robot's controller sees this step.
    pub fn observe(&self) -> Observation<'_> {
        Observation {
            pose: self.world.pose(self.index),
            intensity: self.world.intensity[self.index],
            proximity: self.world.proximity[self.index],
            neighbours: self,
        }
    }
}

impl NeighbourSensor for RobotView<'_> {
    fn for_each_within(&self, max_range_m: f64, visit: &mut dyn FnMut(NeighbourReading)) {
        self.world
            .for_each_neighbour(self.index, max_range_m, visit);
    }

    fn brightest_within(&self, max_range_m: f64, above_intensity: f64) -> Option<NeighbourReading> {
        self.world
            .brightest_neighbour(self.index, max_range_m, above_intensity)
    }
}
