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
    pairs: Vec<(u32, u32)>,
}

impl SweepAndPrune {
    pub fn new(robots: usize) -> Self {
        Self {
            order: (0..robots as u32).collect(),
            pairs: Vec::new(),
        }
    }

    /// Refresh the order from the positions, then collect every pair whose centres are
    /// closer than `reach_m`. Pairs come as `(lower index, higher index)` in a deterministic
    /// order.
    pub fn update(&mut self, x: &[f64], y: &[f64], reach_m: f64) -> &[(u32, u32)] {
        let order = &mut self.order;
        // Insertion sort: near-linear on the nearly sorted order of the previous step.
        for k in 1..order.len() {
            let item = order[k];
            let key = x[item as usize];
            let mut j = k;
            while j > 0 && x[order[j - 1] as usize] > key {
                order[j] = order[j - 1];
                j -= 1;
            }
            order[j] = item;
        }
        self.pairs.clear();
        let reach2 = reach_m * reach_m;
        for (k, &a) in order.iter().enumerate() {
            let (xa, ya) = (x[a as usize], y[a as usize]);
            for &b in &order[k + 1..] {
                let dx = x[b as usize] - xa;
                if dx >= reach_m {
                    break;
                }
                let dy = y[b as usize] - ya;
                if dx * dx + dy * dy < reach2 {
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
