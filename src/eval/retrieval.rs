//! Place-recognition scoring: recall@k of a ranking of references by distance, where a query
//! counts as found at k when one of its k nearest references is a correct one.

use super::EvalError;

/// Recall@k for a set of k, accumulated query by query.
#[derive(Debug, Clone, PartialEq)]
pub struct RecallAtK {
    ks: Vec<usize>,
    found: Vec<usize>,
    queries: usize,
    /// Queries with no correct reference at all (counted as misses).
    unreachable: usize,
}

impl RecallAtK {
    /// Recall at each of `ks` (each ≥ 1).
    pub fn new(ks: &[usize]) -> Result<Self, EvalError> {
        if ks.is_empty() || ks.contains(&0) {
            return Err(EvalError::invalid("k", "needs at least one k, each ≥ 1"));
        }
        Ok(Self {
            ks: ks.to_vec(),
            found: vec![0; ks.len()],
            queries: 0,
            unreachable: 0,
        })
    }

    /// Adds one query: its distance to every reference (smaller = more alike; NaN ranks last)
    /// and whether each reference is a correct answer. Returns the 0-based rank of the first
    /// correct reference. Ties rank by reference index, so the result does not depend on sort
    /// stability.
    pub fn add_query(
        &mut self,
        distances: &[f64],
        correct: &[bool],
    ) -> Result<Option<usize>, EvalError> {
        if distances.len() != correct.len() {
            return Err(EvalError::invalid(
                "query",
                format!(
                    "{} distances for {} references",
                    distances.len(),
                    correct.len()
                ),
            ));
        }
        let key = |d: f64| if d.is_nan() { f64::INFINITY } else { d };
        let mut order: Vec<usize> = (0..distances.len()).collect();
        order.sort_by(|&a, &b| {
            key(distances[a])
                .total_cmp(&key(distances[b]))
                .then(a.cmp(&b))
        });
        let rank = order.iter().position(|&i| correct[i]);
        self.queries += 1;
        match rank {
            Some(r) => {
                for (k, f) in self.ks.iter().zip(&mut self.found) {
                    if r < *k {
                        *f += 1;
                    }
                }
            }
            None => self.unreachable += 1,
        }
        Ok(rank)
    }

    /// Queries added so far.
    pub fn queries(&self) -> usize {
        self.queries
    }

    /// Queries that had no correct reference.
    pub fn unreachable(&self) -> usize {
        self.unreachable
    }

    /// Fraction of queries found within the first `k`; `None` for a k not asked for or before
    /// any query.
    pub fn recall(&self, k: usize) -> Option<f64> {
        let i = self.ks.iter().position(|&x| x == k)?;
        (self.queries > 0).then(|| self.found[i] as f64 / self.queries as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recall_counts_the_rank_of_the_first_correct_reference() {
        let mut r = RecallAtK::new(&[1, 2]).unwrap();
        // Nearest is correct.
        assert_eq!(
            r.add_query(&[0.1, 0.5, 0.9], &[true, false, false])
                .unwrap(),
            Some(0)
        );
        // Correct one is second nearest.
        assert_eq!(
            r.add_query(&[0.1, 0.5, 0.9], &[false, false, true])
                .unwrap(),
            Some(2)
        );
        // Tie at the top: reference 0 ranks first.
        assert_eq!(
            r.add_query(&[0.2, 0.2, f64::NAN], &[false, true, false])
                .unwrap(),
            Some(1)
        );
        // No correct reference.
        assert_eq!(r.add_query(&[0.2, 0.3, 0.4], &[false; 3]).unwrap(), None);
        assert_eq!(r.queries(), 4);
        assert_eq!(r.unreachable(), 1);
        assert_eq!(r.recall(1), Some(0.25));
        assert_eq!(r.recall(2), Some(0.5));
        assert_eq!(r.recall(5), None);
    }

    #[test]
    fn nan_distances_rank_last_and_bad_input_is_refused() {
        let mut r = RecallAtK::new(&[1]).unwrap();
        assert_eq!(
            r.add_query(&[f64::NAN, 3.0], &[true, false]).unwrap(),
            Some(1)
        );
        assert!(r.add_query(&[1.0], &[true, false]).is_err());
        assert_eq!(r.queries(), 1, "a refused query adds nothing");
        assert!(RecallAtK::new(&[]).is_err());
        assert!(RecallAtK::new(&[0]).is_err());
    }
}
