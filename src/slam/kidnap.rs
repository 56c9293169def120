//! §10 kidnap detection on the un-normalised fit score, odometry loss, or a client flag.

use super::config::KidnapConfig;
use crate::geometry::Pose2;

/// Why a kidnap was declared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KidnapCause {
    BadFit,
    OdometryLost,
    ClientFlag,
    /// Another place of the map explains the scan clearly better, frame after frame.
    BetterPlaceElsewhere,
    /// The wheels stood still while the view jumped: the robot was picked up and set down.
    Carried,
}

/// Counts consecutive bad-fit and lost-odometry frames, and places elsewhere that agree.
#[derive(Debug, Clone, Default)]
pub struct KidnapDetector {
    bad_streak: usize,
    lost_streak: usize,
    elsewhere: PlaceTrack,
}

/// Two places found on consecutive frames agree when each moved like the estimate did.
const AGREE_M: f64 = 0.3;
const AGREE_RAD: f64 = 0.17;

/// The last place found, with the estimate it was found at, and how many found in a row agree:
/// a place that is really there moves with the robot from frame to frame.
#[derive(Debug, Clone, Default)]
pub struct PlaceTrack(Option<(Pose2, Pose2, usize)>);

impl PlaceTrack {
    /// Feeds this frame's place (`None` breaks the run); returns how many in a row agree.
    pub fn observe(&mut self, estimate: &Pose2, place: Option<&Pose2>) -> usize {
        let Some(place) = place else {
            self.0 = None;
            return 0;
        };
        let count = match (self.predict(estimate), self.0) {
            (Some(predicted), Some((_, _, n))) => {
                let d = predicted.between(place);
                if d.x.hypot(d.y) <= AGREE_M && d.theta.abs() <= AGREE_RAD {
                    n + 1
                } else {
                    1
                }
            }
            _ => 1,
        };
        self.0 = Some((*estimate, *place, count));
        count
    }

    /// Whether a place is being followed.
    pub fn is_active(&self) -> bool {
        self.0.is_some()
    }

    /// Where the followed place has moved to if it moved as the estimate did since it was found.
    pub fn predict(&self, estimate: &Pose2) -> Option<Pose2> {
        self.0.map(|(last_estimate, last_place, _)| {
            last_place.compose(&last_estimate.between(estimate))
        })
    }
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

    /// Feeds the verified place elsewhere that beat the estimate on this frame (`None` when
    /// there was none): a kidnap once `elsewhere_frames` consecutive ones moved as the estimate.
    pub fn update_elsewhere(
        &mut self,
        config: &KidnapConfig,
        estimate: &Pose2,
        place: Option<&Pose2>,
    ) -> Option<KidnapCause> {
        let count = self.elsewhere.observe(estimate, place);
        (count >= config.elsewhere_frames).then_some(KidnapCause::BetterPlaceElsewhere)
    }

    /// The pending place elsewhere, moved as the estimate moved since it was found.
    pub fn pending_place(&self, estimate: &Pose2) -> Option<Pose2> {
        self.elsewhere.predict(estimate)
    }

    /// Whether the pose is suspect (a place elsewhere is pending, or mapped space fitted badly),
    /// so the map and the keyframes must not learn from it until the doubt clears or a kidnap
    /// is declared. Only judged frames count: a robot entering unmapped space must map it.
    pub fn suspect(&self) -> bool {
        self.elsewhere.is_active() || self.bad_streak > 0
    }

    /// Starts counting afresh (after a kidnap has been handled).
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::wrap_angle;

    #[test]
    fn a_place_that_moves_with_the_robot_counts_up_and_one_that_jumps_starts_again() {
        let mut track = PlaceTrack::default();
        let step = Pose2::new(0.5, 0.0, 0.1);
        let (mut est, mut place) = (Pose2::new(1.0, 2.0, 0.3), Pose2::new(8.0, -1.0, 2.0));
        for n in 1..=4 {
            assert_eq!(track.observe(&est, Some(&place)), n);
            est = est.compose(&step);
            place = place.compose(&step);
        }
        // Followed by odometry, the place is predicted where it moved with the estimate.
        let predicted = track.predict(&est).unwrap();
        assert!(predicted.distance(&place) < 1e-9);
        assert!((wrap_angle(predicted.theta - place.theta)).abs() < 1e-9);
        // A place 1 m off where the last one would have moved to starts a new run.
        let jumped = place.compose(&Pose2::new(1.0, 0.0, 0.0));
        assert_eq!(track.observe(&est, Some(&jumped)), 1);
        assert_eq!(track.observe(&est, None), 0);
        assert!(!track.is_active());
        assert!(track.predict(&est).is_none());
    }

    #[test]
    fn three_bad_frames_make_a_kidnap_and_good_frames_never_do() {
        let cfg = KidnapConfig::default();
        let mut d = KidnapDetector::default();
        for _ in 0..1000 {
            assert_eq!(d.update(&cfg, Some(0.9), true), None);
        }
        assert!(!d.suspect());
        assert_eq!(d.update(&cfg, Some(0.1), true), None);
        // A bad fit in mapped space holds the map back; an unjudged frame keeps the count.
        assert!(d.suspect());
        assert_eq!(d.update(&cfg, None, true), None);
        assert!(d.suspect());
        assert_eq!(d.update(&cfg, Some(0.1), true), None);
        assert_eq!(d.update(&cfg, Some(0.1), true), Some(KidnapCause::BadFit));
    }

    #[test]
    fn places_elsewhere_that_move_with_the_estimate_make_a_kidnap() {
        let cfg = KidnapConfig::default();
        let mut d = KidnapDetector::default();
        let step = Pose2::new(0.4, 0.0, 0.1);
        let (mut est, mut place) = (Pose2::new(20.0, 0.0, 0.0), Pose2::new(5.0, 0.0, 0.0));
        for _ in 1..cfg.elsewhere_frames {
            assert_eq!(d.update_elsewhere(&cfg, &est, Some(&place)), None);
            assert!(d.suspect());
            est = est.compose(&step);
            place = place.compose(&step);
        }
        assert_eq!(
            d.update_elsewhere(&cfg, &est, Some(&place)),
            Some(KidnapCause::BetterPlaceElsewhere)
        );
    }

    #[test]
    fn places_elsewhere_that_disagree_or_lapse_do_not() {
        let cfg = KidnapConfig::default();
        let mut d = KidnapDetector::default();
        let est = Pose2::new(20.0, 0.0, 0.0);
        assert_eq!(
            d.update_elsewhere(&cfg, &est, Some(&Pose2::new(5.0, 0.0, 0.0))),
            None
        );
        // A different place on the next frame starts the count again.
        assert_eq!(
            d.update_elsewhere(&cfg, &est, Some(&Pose2::new(9.0, 3.0, 0.0))),
            None
        );
        // A frame without one forgets the pending place.
        assert_eq!(d.update_elsewhere(&cfg, &est, None), None);
        assert!(!d.suspect());
        assert_eq!(
            d.update_elsewhere(&cfg, &est, Some(&Pose2::new(9.0, 3.0, 0.0))),
            None
        );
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
