//! Histogram thresholds shared by both filters (§2): Otsu's between-class variance and Ng's
//! valley-emphasis variant. Class 2 (levels > t) is the foreground.

/// Which criterion to maximise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// σ_B²(t) = (μ_T·ω1 − μ)² / (ω1·ω2)
    Otsu,
    /// η(t) = (1 − p_t)·(ω1·μ1² + ω2·μ2²)   (Ng 2006)
    ValleyEmphasis,
}

/// The criterion at every level t ∈ [0, L−2]; `None` where ω1(t) is 0 or 1 (no split).
pub fn scores(hist: &[u64], method: Method) -> Vec<Option<f64>> {
    let total: u64 = hist.iter().sum();
    if total == 0 || hist.len() < 2 {
        return vec![None; hist.len().saturating_sub(1)];
    }
    let n = total as f64;
    let mu_t: f64 = hist
        .iter()
        .enumerate()
        .map(|(i, &h)| i as f64 * h as f64)
        .sum::<f64>()
        / n;
    let (mut w1, mut mu) = (0.0f64, 0.0f64);
    let mut out = Vec::with_capacity(hist.len() - 1);
    for (t, &h) in hist[..hist.len() - 1].iter().enumerate() {
        let p = h as f64 / n;
        w1 += p;
        mu += t as f64 * p;
        let w2 = 1.0 - w1;
        if w1 <= 1e-12 || w2 <= 1e-12 {
            out.push(None);
            continue;
        }
        let score = match method {
            Method::Otsu => (mu_t * w1 - mu).powi(2) / (w1 * w2),
            Method::ValleyEmphasis => {
                let (mu1, mu2) = (mu / w1, (mu_t - mu) / w2);
                (1.0 - p) * (w1 * mu1 * mu1 + w2 * mu2 * mu2)
            }
        };
        out.push(Some(score));
    }
    out
}

/// t* = argmax of the criterion (smallest t on ties), `None` if no level splits the histogram.
pub fn threshold(hist: &[u64], method: Method) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (t, s) in scores(hist, method).into_iter().enumerate() {
        if let Some(s) = s
            && best.is_none_or(|(_, b)| s > b)
        {
            best = Some((t, s));
        }
    }
    best.map(|(t, _)| t)
}

/// Otsu's threshold.
pub fn otsu(hist: &[u64]) -> Option<usize> {
    threshold(hist, Method::Otsu)
}

/// The valley-emphasis threshold.
pub fn valley_emphasis(hist: &[u64]) -> Option<usize> {
    threshold(hist, Method::ValleyEmphasis)
}

#[cfg(test)]
mod tests {
    use super::*;

    const H: [u64; 8] = [0, 6, 10, 2, 1, 1, 10, 2];

    #[test]
    fn worked_table() {
        let otsu_s = scores(&H, Method::Otsu);
        let ve_s = scores(&H, Method::ValleyEmphasis);
        let table = [
            (2, 3.87598, 11.54382),
            (3, 4.23997, 16.08282),
            (4, 4.21894, 16.59855),
            (5, 3.97194, 16.35926),
        ];
        for (t, s, e) in table {
            assert!((otsu_s[t].unwrap() - s).abs() < 1e-4, "otsu {t}");
            assert!((ve_s[t].unwrap() - e).abs() < 1e-4, "ve {t}");
        }
        assert_eq!(otsu_s[0], None);
        assert_eq!(otsu(&H), Some(3));
        assert_eq!(valley_emphasis(&H), Some(4));
    }

    #[test]
    fn degenerate_histograms_give_none() {
        assert_eq!(otsu(&[0; 256]), None);
        let mut one = [0u64; 256];
        one[77] = 1000;
        assert_eq!(otsu(&one), None);
        assert_eq!(valley_emphasis(&one), None);
        assert_eq!(otsu(&[]), None);
    }

    #[test]
    fn ties_take_the_smallest_level() {
        // Symmetric two-bin histogram: every split between the bins scores the same.
        let mut h = [0u64; 8];
        h[1] = 5;
        h[6] = 5;
        assert_eq!(otsu(&h), Some(1));
    }
}
