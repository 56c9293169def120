//! The robot's planned motion: rotate in place towards the next waypoint, then drive to it, with
//! trapezoidal speed profiles (cruise 0.35–0.55 m/s, turns at most 0.6 rad/s ≈ 34°/s). The route
//! is a closed loop: after the last waypoint it drives back to the first and turns to the
//! starting heading, so pass two begins exactly where pass one began.

use super::SimError;
use crate::geometry::{Pose2, wrap_angle};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Highest turning rate, rad/s.
pub const MAX_TURN_RATE: f64 = 0.6;
/// Angular acceleration, rad/s².
const TURN_ACCEL: f64 = 1.2;
/// Linear acceleration, m/s².
const DRIVE_ACCEL: f64 = 0.4;
/// Cruise speed range, m/s (chosen per leg from the seed).
pub const SPEED_RANGE: (f64, f64) = (0.35, 0.55);

/// A trapezoidal (or triangular) motion profile over `total` units.
#[derive(Debug, Clone, Copy)]
struct Profile {
    total: f64,
    vmax: f64,
    acc: f64,
}

impl Profile {
    fn new(total: f64, vmax: f64, acc: f64) -> Self {
        let vpeak = vmax.min((total * acc).sqrt());
        Self {
            total,
            vmax: vpeak,
            acc,
        }
    }

    fn duration(&self) -> f64 {
        if self.total <= 0.0 {
            return 0.0;
        }
        let t_acc = self.vmax / self.acc;
        let d_acc = 0.5 * self.acc * t_acc * t_acc;
        2.0 * t_acc + (self.total - 2.0 * d_acc).max(0.0) / self.vmax
    }

    /// Distance covered after time t.
    fn at(&self, t: f64) -> f64 {
        let dur = self.duration();
        if t <= 0.0 || self.total <= 0.0 {
            return 0.0;
        }
        if t >= dur {
            return self.total;
        }
        let t_acc = self.vmax / self.acc;
        if t < t_acc {
            0.5 * self.acc * t * t
        } else if t > dur - t_acc {
            let r = dur - t;
            self.total - 0.5 * self.acc * r * r
        } else {
            0.5 * self.acc * t_acc * t_acc + self.vmax * (t - t_acc)
        }
    }
}

#[derive(Debug, Clone, Copy)]
enum Leg {
    Turn {
        at: [f64; 2],
        from: f64,
        delta: f64,
        profile: Profile,
    },
    Drive {
        from: [f64; 2],
        heading: f64,
        profile: Profile,
    },
}

impl Leg {
    fn duration(&self) -> f64 {
        match self {
            Leg::Turn { profile, .. } | Leg::Drive { profile, .. } => profile.duration(),
        }
    }

    fn pose(&self, t: f64) -> Pose2 {
        match *self {
            Leg::Turn {
                at,
                from,
                delta,
                profile,
            } => Pose2::new(at[0], at[1], from + delta.signum() * profile.at(t)),
            Leg::Drive {
                from,
                heading,
                profile,
            } => {
                let s = profile.at(t);
                Pose2::new(
                    from[0] + s * heading.cos(),
                    from[1] + s * heading.sin(),
                    heading,
                )
            }
        }
    }
}

/// The timed route: the ground-truth base pose at any time of one pass.
#[derive(Debug, Clone)]
pub struct Route {
    legs: Vec<(f64, Leg)>,
    duration_s: f64,
    length_m: f64,
}

impl Route {
    /// Plans the loop through `waypoints`; the seed picks each leg's cruise speed.
    pub fn plan(waypoints: &[[f64; 2]], seed: u64) -> Result<Self, SimError> {
        if waypoints.len() < 2 {
            return Err(SimError::World(
                "route: needs at least two waypoints".into(),
            ));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x005e_ed0f_0a7e);
        let mut pts: Vec<[f64; 2]> = waypoints.to_vec();
        pts.push(waypoints[0]);
        let first_heading = heading(pts[0], pts[1]);
        let mut legs = Vec::new();
        let mut theta = first_heading;
        let mut t = 0.0;
        let mut length_m = 0.0;
        let mut push = |leg: Leg, t: &mut f64| {
            let d = leg.duration();
            if d > 0.0 {
                legs.push((*t, leg));
                *t += d;
            }
        };
        for w in pts.windows(2) {
            let dist = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
            if dist < 1e-6 {
                continue;
            }
            let h = heading(w[0], w[1]);
            let delta = wrap_angle(h - theta);
            push(turn(w[0], theta, delta), &mut t);
            let speed = rng.random_range(SPEED_RANGE.0..=SPEED_RANGE.1);
            push(
                Leg::Drive {
                    from: w[0],
                    heading: h,
                    profile: Profile::new(dist, speed, DRIVE_ACCEL),
                },
                &mut t,
            );
            length_m += dist;
            theta = h;
        }
        let delta = wrap_angle(first_heading - theta);
        push(turn(waypoints[0], theta, delta), &mut t);
        if legs.is_empty() {
            return Err(SimError::World("route: all waypoints coincide".into()));
        }
        Ok(Self {
            legs,
            duration_s: t,
            length_m,
        })
    }

    /// Time one pass takes, seconds.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Path length of one pass, metres.
    pub fn length_m(&self) -> f64 {
        self.length_m
    }

    /// The base pose `t` seconds into the route; times beyond one pass wrap to the next pass.
    pub fn pose_at(&self, t: f64) -> Pose2 {
        let t = t.rem_euclid(self.duration_s);
        let i = self.legs.partition_point(|(start, _)| *start <= t);
        let (start, leg) = self.legs[i.saturating_sub(1)];
        leg.pose(t - start)
    }
}

fn turn(at: [f64; 2], from: f64, delta: f64) -> Leg {
    Leg::Turn {
        at,
        from,
        delta,
        profile: Profile::new(delta.abs(), MAX_TURN_RATE, TURN_ACCEL),
    }
}

fn heading(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[1] - a[1]).atan2(b[0] - a[0])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::default_world;

    #[test]
    fn default_route_is_long_closed_and_within_speed_limits() {
        let world = default_world();
        let route = Route::plan(&world.route, 1).unwrap();
        assert!(route.length_m() >= 150.0, "{}", route.length_m());
        let start = route.pose_at(0.0);
        let end = route.pose_at(route.duration_s() - 1e-9);
        assert!(start.distance(&end) < 1e-6);
        assert!(wrap_angle(start.theta - end.theta).abs() < 1e-6);
        let dt = 0.05;
        let mut prev = route.pose_at(0.0);
        let mut t = dt;
        while t < route.duration_s() {
            let p = route.pose_at(t);
            let v = p.distance(&prev) / dt;
            let w = wrap_angle(p.theta - prev.theta).abs() / dt;
            assert!(v <= SPEED_RANGE.1 + 1e-6, "speed {v} at {t}");
            assert!(w <= 45f64.to_radians(), "turn rate {w} at {t}");
            prev = p;
            t += dt;
        }
    }

    #[test]
    fn a_known_time_has_a_known_pose() {
        let route = Route::plan(&[[0.0, 0.0], [10.0, 0.0]], 3).unwrap();
        // Leg one drives east from the origin; halfway through it the robot is at x = 5.
        let (_, leg) = route.legs[0];
        let half = leg.duration() / 2.0;
        let p = route.pose_at(half);
        assert!((p.x - 5.0).abs() < 1e-9 && p.y.abs() < 1e-12 && p.theta.abs() < 1e-12);
    }
}
