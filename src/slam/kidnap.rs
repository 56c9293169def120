//! §10 kidnap detection on the un-normalised fit score, odometry loss, or a client flag.

use super::config::KidnapConfig;

/// Why a kidnap was declared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KidnapCause {
    BadFit,
    OdometryLost,
    ClientFlag,
}

/// Counts consecutive bad-fit and lost-odometry frames.
#[derive(Debug, Clone, Default)]
pub struct KidnapDetector {
    bad_streak: usize,
    lost_streak: usize,
}

impl KidnapDetector {
    /// Feeds one frame: `best_score` is s_t (`None` for a frame skipped by the start-up rule,
    /// which is not scored), `odometry_ok` whether odometry came with it.
    pub fn update(
        &mut self,
        config: &KidnapConfig,
        best_score: Option<f64>,
        odometry_ok: bool,
    ) -> Option<KidnapCause> {
        if let Some(s) = best_score {
            if s < config.gamma {
                self.bad_streak += 1;
            } else {
                self.bad_streak = 0;
            }
        }
        if odometry_ok {
            self.lost_streak = 0;
        } else {
            self.lost_streak += 1;
        }
        if self.bad_streak >= config.bad_frames {
            Some(KidnapCause::BadFit)
        } else if self.lost_streak >= config.lost_frames {
            Some(KidnapCause::OdometryLost)
        } else {
            None
        }
    }

    /// Starts counting afresh (after a kidnap has been handled).
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_bad_frames_make_a_kidnap_and_good_frames_never_do() {
        let cfg = KidnapConfig::default();
        let mut d = KidnapDetector::default();
        for _ in 0..1000 {
            assert_eq!(d.update(&cfg, Some(0.9), true), None);
        }
        assert_eq!(d.update(&cfg, Some(0.1), true), None);
        assert_eq!(d.update(&cfg, None, true), None);
        assert_eq!(d.update(&cfg, Some(0.1), true), None);
        assert_eq!(d.update(&cfg, Some(0.1), true), Some(KidnapCause::BadFit));
    }

    #[test]
    fn lost_odometry_for_k_lost_frames_is_a_kidnap() {
        let cfg = KidnapConfig::default();
        let mut d = KidnapDetector::default();
        for _ in 0..14 {
            assert_eq!(d.update(&cfg, Some(0.9), false), None);
        }
        assert_eq!(
            d.update(&cfg, Some(0.9), false),
            Some(KidnapCause::OdometryLost)
        );
    }
}
