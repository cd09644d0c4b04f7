//! A uniform grid over the arena: which points (robots or targets) lie near a place, in
//! time that depends on how many are near, not on how many there are.
//!
//! Large swarms only: the world uses it from [`GRID_MIN_POINTS`] points on, and plain scans
//! below, where a scan of a few dozen points costs less than filling the grid. Both give
//! the same answers (the world's tests compare them), so the threshold decides speed, not
//! results.

/// Point counts from which the world indexes robots or targets in a grid.
pub const GRID_MIN_POINTS: usize = 64;

/// The grid has at most this many cells along a side, whatever the arena and cell size
/// asked for, so its memory stays bounded (a larger cell only means more candidates).
const MAX_CELLS_PER_SIDE: usize = 512;

/// Points binned into square cells, each cell's points in ascending index. Points outside
/// the arena are binned into the nearest border cell, so a query still finds them.
#[derive(Debug, Clone, Default)]
pub struct CellGrid {
    inv_cell_m: f64,
    cols: usize,
    rows: usize,
    /// `start[c]..start[c + 1]` indexes `items` for cell `c` (row-major).
    start: Vec<u32>,
    items: Vec<u32>,
    /// Cell of each point at the last rebuild (scratch of the counting sort).
    cell_of: Vec<u32>,
}

impl CellGrid {
    /// A grid over `width_m` × `height_m` with cells of at least `cell_m` (larger when the
    /// side would need more than `MAX_CELLS_PER_SIDE` cells).
    pub fn new(width_m: f64, height_m: f64, cell_m: f64) -> Self {
        let side = width_m.max(height_m);
        let cell_m = if cell_m.is_finite() && cell_m > 0.0 {
            cell_m.max(side / MAX_CELLS_PER_SIDE as f64)
        } else {
            side.max(f64::MIN_POSITIVE)
        };
        let count = |len: f64| ((len / cell_m).ceil() as usize).clamp(1, MAX_CELLS_PER_SIDE);
        let (cols, rows) = (count(width_m), count(height_m));
        Self {
            inv_cell_m: 1.0 / cell_m,
            cols,
            rows,
            start: vec![0; cols * rows + 1],
            items: Vec::new(),
            cell_of: Vec::new(),
        }
    }

    fn col(&self, x: f64) -> usize {
        // `as usize` saturates: negative and NaN give 0, +inf the largest value.
        ((x * self.inv_cell_m) as usize).min(self.cols - 1)
    }

    fn row(&self, y: f64) -> usize {
        ((y * self.inv_cell_m) as usize).min(self.rows - 1)
    }

    /// Bin the points `0..n`, point `i` at `at(i)` = `(x, y)` (a counting sort:
    /// O(points + cells)).
    pub fn rebuild(&mut self, n: usize, at: impl Fn(usize) -> (f64, f64)) {
        self.cell_of.clear();
        for i in 0..n {
            let (x, y) = at(i);
            let cell = self.row(y) * self.cols + self.col(x);
            self.cell_of.push(cell as u32);
        }
        self.start.fill(0);
        for &c in &self.cell_of {
            self.start[c as usize + 1] += 1;
        }
        for c in 1..self.start.len() {
            self.start[c] += self.start[c - 1];
        }
        self.items.resize(n, 0);
        // Fill each cell from its start in ascending point index; `start[c]` runs ahead as
        // the cell fills and ends at the next cell's start, so shift back afterwards.
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.start[c as usize];
            self.items[*slot as usize] = i as u32;
            *slot += 1;
        }
        for c in (1..self.start.len()).rev() {
            self.start[c] = self.start[c - 1];
        }
        self.start[0] = 0;
    }

    /// Visit every point binned in a cell that overlaps the square of half-side `reach_m`
    /// around `(x, y)`: a superset of the points within `reach_m`, cell by cell (each
    /// cell's points in ascending index). The caller checks distances.
    pub fn for_each_near(&self, x: f64, y: f64, reach_m: f64, mut visit: impl FnMut(usize)) {
        let (c0, c1) = (self.col(x - reach_m), self.col(x + reach_m));
        let (r0, r1) = (self.row(y - reach_m), self.row(y + reach_m));
        for row in r0..=r1 {
            let first = row * self.cols;
            let (a, b) = (
                self.start[first + c0] as usize,
                self.start[first + c1 + 1] as usize,
            );
            // Cells c0..=c1 of a row are contiguous in `items`.
            for &i in &self.items[a..b] {
                visit(i as usize);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scatter(n: usize, side: f64) -> (Vec<f64>, Vec<f64>) {
        // Deterministic, with points on and beyond the borders.
        let x = (0..n)
            .map(|i| ((i * 37) % 101) as f64 / 100.0 * (side + 0.2) - 0.1)
            .collect();
        let y = (0..n)
            .map(|i| ((i * 53) % 97) as f64 / 96.0 * (side + 0.2) - 0.1)
            .collect();
        (x, y)
    }

    #[test]
    fn finds_every_point_within_reach_and_each_once() {
        let side = 4.0;
        let (x, y) = scatter(300, side);
        for cell_m in [0.1, 0.37, 1.0, 10.0, 0.0, f64::NAN] {
            let mut grid = CellGrid::new(side, side, cell_m);
            grid.rebuild(x.len(), |i| (x[i], y[i]));
            for (qx, qy, reach) in [(0.0, 0.0, 0.5), (2.0, 1.3, 0.8), (3.95, 4.1, 0.3)] {
                let mut seen = vec![0u32; x.len()];
                grid.for_each_near(qx, qy, reach, |i| seen[i] += 1);
                for i in 0..x.len() {
                    assert!(seen[i] <= 1, "point {i} visited twice (cell {cell_m})");
                    let d2 = (x[i] - qx).powi(2) + (y[i] - qy).powi(2);
                    if d2 <= reach * reach {
                        assert_eq!(seen[i], 1, "point {i} within reach missed (cell {cell_m})");
                    }
                }
            }
        }
    }

    #[test]
    fn cells_hold_points_in_ascending_index_and_rebuild_replaces_them() {
        let (x, y) = scatter(200, 4.0);
        let mut grid = CellGrid::new(4.0, 4.0, 0.5);
        grid.rebuild(x.len(), |i| (x[i], y[i]));
        grid.rebuild(50, |i| (x[i], y[i]));
        let mut all = vec![];
        grid.for_each_near(2.0, 2.0, 10.0, |i| all.push(i));
        all.sort();
        assert_eq!(all, (0..50).collect::<Vec<_>>());
        // Within one cell, ascending.
        let mut one = vec![];
        grid.for_each_near(0.2, 0.2, 0.0, |i| one.push(i));
        assert!(one.windows(2).all(|w| w[0] < w[1]), "{one:?}");
    }

    #[test]
    fn cell_count_is_bounded() {
        let grid = CellGrid::new(1e6, 1e6, 1e-6);
        assert!(grid.start.len() <= MAX_CELLS_PER_SIDE * MAX_CELLS_PER_SIDE + 1);
    }
}
