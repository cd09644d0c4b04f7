//! Sweep-and-prune broad phase: robots kept sorted by x, so the pairs that can touch or see
//! each other are found in about O(N) per step.
//!
//! With 50 robots a uniform grid spends more time clearing its cells than sorting robots
//! does; the order changes little from one 64-ms step to the next (a robot moves at most
//! 8 mm), so an insertion sort of the previous order costs about N comparisons.

/// Robots sorted along x, and the candidate pairs found from that order.
#[derive(Debug, Clone, Default)]
pub struct SweepAndPrune {
    order: Vec<u32>,
    /// The robots' x and y in `order`'s order, so that the sort and the sweep read
    /// memory in sequence rather than through the index.
    sorted_x: Vec<f64>,
    sorted_y: Vec<f64>,
    pairs: Vec<(u32, u32)>,
}

impl SweepAndPrune {
    pub fn new(robots: usize) -> Self {
        Self {
            order: (0..robots as u32).collect(),
            sorted_x: Vec::with_capacity(robots),
            sorted_y: Vec::with_capacity(robots),
            pairs: Vec::new(),
        }
    }

    /// Refresh the order from the positions, then collect every pair whose centres are
    /// closer than `reach_m`. Pairs come as `(lower index, higher index)` in a deterministic
    /// order.
    pub fn update(&mut self, x: &[f64], y: &[f64], reach_m: f64) -> &[(u32, u32)] {
        let (order, sorted_x, sorted_y) = (&mut self.order, &mut self.sorted_x, &mut self.sorted_y);
        sorted_x.clear();
        sorted_x.extend(order.iter().map(|&i| x[i as usize]));
        // Insertion sort: near-linear on the nearly sorted order of the previous step.
        for k in 1..order.len() {
            let (item, key) = (order[k], sorted_x[k]);
            let mut j = k;
            while j > 0 && sorted_x[j - 1] > key {
                order[j] = order[j - 1];
                sorted_x[j] = sorted_x[j - 1];
                j -= 1;
            }
            order[j] = item;
            sorted_x[j] = key;
        }
        sorted_y.clear();
        sorted_y.extend(order.iter().map(|&i| y[i as usize]));
        self.pairs.clear();
        let reach2 = reach_m * reach_m;
        let n = order.len();
        let (xs, ys) = (&sorted_x[..n], &sorted_y[..n]);
        for k in 0..n {
            let (a, xa, ya) = (order[k], xs[k], ys[k]);
            for j in k + 1..n {
                let dx = xs[j] - xa;
                if dx >= reach_m {
                    break;
                }
                let dy = ys[j] - ya;
                if dx * dx + dy * dy < reach2 {
                    let b = order[j];
                    self.pairs.push((a.min(b), a.max(b)));
                }
            }
        }
        &self.pairs
    }

    /// The pairs found by the last [`update`](Self::update).
    pub fn pairs(&self) -> &[(u32, u32)] {
        &self.pairs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_exactly_the_close_pairs() {
        // A deterministic scatter, compared with the all-pairs answer.
        let n = 60;
        let x: Vec<f64> = (0..n).map(|i| ((i * 37) % 101) as f64 * 0.04).collect();
        let y: Vec<f64> = (0..n).map(|i| ((i * 53) % 97) as f64 * 0.04).collect();
        let mut sap = SweepAndPrune::new(n);
        let mut found: Vec<_> = sap.update(&x, &y, 0.3).to_vec();
        found.sort();
        let mut brute = vec![];
        for a in 0..n {
            for b in a + 1..n {
                let d2 = (x[a] - x[b]).powi(2) + (y[a] - y[b]).powi(2);
                if d2 < 0.09 {
                    brute.push((a as u32, b as u32));
                }
            }
        }
        assert_eq!(found, brute);
        assert!(!brute.is_empty());
    }
}
