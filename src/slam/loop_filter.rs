//! §12 loop-closure detection as a Bayes filter over hypotheses (Angeli et al. 2008):
//! "no closure" (−1) or keyframe i, with a banded transition and the μ+σ likelihood.

/// Posterior over {no closure} ∪ candidate keyframes.
#[derive(Debug, Clone)]
pub struct LoopFilter {
    /// p(S = −1).
    none: f64,
    /// p(S = i) for the candidate keyframes 0..n.
    cands: Vec<f64>,
}

impl Default for LoopFilter {
    fn default() -> Self {
        Self {
            none: 1.0,
            cands: Vec::new(),
        }
    }
}

fn gauss(d: i64) -> f64 {
    (-(d * d) as f64 / 2.0).exp()
}

/// The §12 likelihoods for similarity scores `s`: (L(−1), L(i)).
pub fn likelihoods(s: &[f64]) -> (f64, Vec<f64>) {
    let n = s.len();
    if n == 0 {
        return (1.0, Vec::new());
    }
    let mu = s.iter().sum::<f64>() / n as f64;
    let sigma = (s.iter().map(|x| (x - mu).powi(2)).sum::<f64>() / n as f64).sqrt();
    if sigma <= 0.0 || mu <= 0.0 {
        return (1.0, vec![1.0; n]);
    }
    let l = s
        .iter()
        .map(|&x| {
            if x >= mu + sigma {
                (x - sigma) / mu
            } else {
                1.0
            }
        })
        .collect();
    (mu / sigma + 1.0, l)
}

impl LoopFilter {
    /// The posterior: (p(−1), p(i) per candidate).
    pub fn posterior(&self) -> (f64, &[f64]) {
        (self.none, &self.cands)
    }

    /// One predict + update step with the similarity score of each of the `s.len()` candidate
    /// keyframes (new candidates enter with the mass p(i|−1)).
    pub fn update(&mut self, s: &[f64]) {
        let n = s.len();
        self.cands.resize(n, 0.0);
        let w = 2i64;
        let norm: f64 = (-w..=w).map(gauss).sum();
        let mut prior = vec![0.0; n];
        let prior_none = 0.9 * self.none + 0.1 * self.cands.iter().sum::<f64>();
        for (i, p) in prior.iter_mut().enumerate() {
            let mut v = if n > 0 {
                0.1 / n as f64 * self.none
            } else {
                0.0
            };
            let lo = i.saturating_sub(w as usize);
            let hi = (i + w as usize).min(n.saturating_sub(1));
            for j in lo..=hi {
                v += 0.9 * gauss(i as i64 - j as i64) / norm * self.cands[j];
            }
            *p = v;
        }
        let (l_none, l) = likelihoods(s);
        let mut none = l_none * prior_none;
        let mut cands: Vec<f64> = prior.iter().zip(&l).map(|(p, l)| p * l).collect();
        let total = none + cands.iter().sum::<f64>();
        if total > 0.0 {
            none /= total;
            cands.iter_mut().for_each(|c| *c /= total);
        }
        self.none = none;
        self.cands = cands;
    }

    /// The best hypothesis if the posterior mass within ±w keyframes of it reaches `threshold`
    /// (the banded transition spreads a persistent match over its neighbours, as in Angeli et al.).
    pub fn accepted(&self, threshold: f64) -> Option<usize> {
        let (i, _) = self
            .cands
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))?;
        let lo = i.saturating_sub(2);
        let hi = (i + 2).min(self.cands.len() - 1);
        let mass: f64 = self.cands[lo..=hi].iter().sum();
        (mass >= threshold).then_some(i)
    }

    /// After an accepted closure: all mass back on "no closure".
    pub fn reset(&mut self) {
        self.none = 1.0;
        self.cands.iter_mut().for_each(|c| *c = 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn worked_example_of_section_12() {
        let s = [0.1, 0.1, 0.2, 0.1, 0.9, 0.1];
        let (l_none, l) = likelihoods(&s);
        assert!((l_none - 1.85332).abs() < 1e-5);
        assert!((l[4] - 2.42811).abs() < 1e-5);
        assert!(l.iter().enumerate().all(|(i, &v)| i == 4 || v == 1.0));
        let mut f = LoopFilter::default();
        f.update(&s);
        let (none, c) = f.posterior();
        assert!((none - 0.93091).abs() < 1e-5, "{none}");
        assert!((c[4] - 0.02259).abs() < 1e-5);
        assert!((c[0] - 0.00931).abs() < 1e-5);
        assert_eq!(f.accepted(0.8), None);
    }

    #[test]
    fn equal_scores_give_a_flat_likelihood() {
        let (l_none, l) = likelihoods(&[0.4; 5]);
        assert_eq!(l_none, 1.0);
        assert!(l.iter().all(|&v| v == 1.0));
    }

    #[test]
    fn persistent_evidence_closes_the_loop() {
        let mut f = LoopFilter::default();
        let mut s = [0.05; 20];
        s[10] = 0.95;
        f.update(&s);
        assert_eq!(f.accepted(0.8), None);
        for _ in 0..11 {
            f.update(&s);
        }
        assert_eq!(f.accepted(0.8), Some(10));
        f.reset();
        assert_eq!(f.accepted(0.8), None);
    }
}
