//! Summary statistics of an error vector, as evo reports them.

use serde::Serialize;

/// evo's statistics of a list of errors: rmse, mean, median (numpy's: the mean of the two middle
/// values for an even count), population std, min, max, sum of squares, and the count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorStats {
    pub rmse: f64,
    pub mean: f64,
    pub median: f64,
    pub std: f64,
    pub min: f64,
    pub max: f64,
    pub sse: f64,
    pub pairs: usize,
}

impl ErrorStats {
    /// Statistics of `errors`; `None` when there are none.
    pub fn from_errors(errors: &[f64]) -> Option<Self> {
        if errors.is_empty() {
            return None;
        }
        let n = errors.len() as f64;
        let sse: f64 = errors.iter().map(|e| e * e).sum();
        let mean = errors.iter().sum::<f64>() / n;
        let var = errors.iter().map(|e| (e - mean) * (e - mean)).sum::<f64>() / n;
        let mut sorted = errors.to_vec();
        sorted.sort_by(f64::total_cmp);
        let mid = sorted.len() / 2;
        let median = if sorted.len() % 2 == 1 {
            sorted[mid]
        } else {
            (sorted[mid - 1] + sorted[mid]) / 2.0
        };
        Some(Self {
            rmse: (sse / n).sqrt(),
            mean,
            median,
            std: var.sqrt(),
            min: sorted[0],
            max: sorted[sorted.len() - 1],
            sse,
            pairs: errors.len(),
        })
    }

    /// The statistics as one JSON object with the keys in evo's order plus `pairs`.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_numpy_on_a_small_vector() {
        let s = ErrorStats::from_errors(&[3.0, 1.0, 4.0, 1.0]).unwrap();
        assert_eq!(s.pairs, 4);
        assert_eq!(s.median, 2.0);
        assert_eq!(s.mean, 2.25);
        assert_eq!(s.sse, 27.0);
        assert!((s.rmse - (27.0f64 / 4.0).sqrt()).abs() < 1e-15);
        assert!((s.std - 1.299_038_105_676_658).abs() < 1e-14);
        assert_eq!((s.min, s.max), (1.0, 4.0));
        let odd = ErrorStats::from_errors(&[5.0, 1.0, 2.0]).unwrap();
        assert_eq!(odd.median, 2.0);
    }

    #[test]
    fn no_errors_no_stats() {
        assert!(ErrorStats::from_errors(&[]).is_none());
    }

    #[test]
    fn json_has_exactly_the_documented_keys() {
        let s = ErrorStats::from_errors(&[1.0, 2.0]).unwrap();
        let v: serde_json::Value = serde_json::from_str(&s.to_json()).unwrap();
        assert_eq!(v.as_object().unwrap().len(), 8);
        let text = s.to_json();
        let order: Vec<usize> = [
            "rmse", "mean", "median", "std", "min", "max", "sse", "pairs",
        ]
        .iter()
        .map(|k| text.find(&format!("\"{k}\"")).unwrap())
        .collect();
        assert!(order.windows(2).all(|w| w[0] < w[1]), "{text}");
        assert_eq!(v["pairs"], 2);
    }
}
