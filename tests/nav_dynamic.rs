//! A plan through a building's long passage while objects are removed and added (a seeded
//! script in the spirit of the simulator's `dynamic` scenario): after every change the D* Lite
//! plan must equal A* from scratch and never touch a blocked cell.

use dikslam::geometry::Pose2;
use dikslam::nav::{CellClass, CostParams, Costmap, LivePlanner, NavError, astar};
use dikslam::slam::{FREE, OCCUPIED, OccupancyMap};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const RES_M: f64 = 0.05;

fn fill(m: &mut OccupancyMap, (x0, y0): (f64, f64), (x1, y1): (f64, f64), value: i8) {
    let (cx0, cy0) = m.world_to_cell_unbounded(x0, y0);
    let (cx1, cy1) = m.world_to_cell_unbounded(x1, y1);
    for y in cy0..=cy1 {
        for x in cx0..=cx1 {
            if m.contains(x, y) {
                m.set(x, y, value).unwrap();
            }
        }
    }
}

/// 30 m × 12 m: a 3 m long passage (y 4.5–7.5 m) between two rows of five rooms with doors.
fn building() -> OccupancyMap {
    let mut m = OccupancyMap::filled(600, 240, RES_M, Pose2::identity(), FREE).unwrap();
    let w = 0.1;
    fill(&mut m, (0.0, 0.0), (30.0, w), OCCUPIED);
    fill(&mut m, (0.0, 12.0 - w), (30.0, 12.0), OCCUPIED);
    fill(&mut m, (0.0, 0.0), (w, 12.0), OCCUPIED);
    fill(&mut m, (30.0 - w, 0.0), (30.0, 12.0), OCCUPIED);
    for y in [4.5, 7.5] {
        fill(&mut m, (0.0, y), (30.0, y + w), OCCUPIED);
    }
    for i in 0..5 {
        let x = 6.0 * f64::from(i);
        if i > 0 {
            fill(&mut m, (x, 0.0), (x + w, 4.5), OCCUPIED);
            fill(&mut m, (x, 7.5), (x + w, 12.0), OCCUPIED);
        }
        fill(&mut m, (x + 2.5, 4.5), (x + 3.5, 4.5 + w), FREE);
        fill(&mut m, (x + 2.5, 7.5), (x + 3.5, 7.5 + w), FREE);
    }
    m
}

/// 14 objects (0.4–0.8 m boxes) along the long passage, as in the thesis' scenario.
fn objects(rng: &mut ChaCha8Rng) -> Vec<((f64, f64), f64)> {
    (0..14)
        .map(|i| {
            let x = 1.5 + 2.0 * f64::from(i) + rng.random_range(-0.4..0.4);
            let y = rng.random_range(5.2..6.8);
            ((x, y), rng.random_range(0.2..0.4))
        })
        .collect()
}

fn with_objects(base: &OccupancyMap, objs: &[((f64, f64), f64)], present: &[bool]) -> OccupancyMap {
    let mut m = base.clone();
    for (&((x, y), h), &on) in objs.iter().zip(present) {
        if on {
            fill(&mut m, (x - h, y - h), (x + h, y + h), OCCUPIED);
        }
    }
    m
}

#[test]
fn passage_plan_stays_valid_as_objects_come_and_go() {
    let base = building();
    let params = CostParams::default();
    for seed in [1u64, 2, 3] {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let objs = objects(&mut rng);
        let mut present = vec![true; objs.len()];
        let mut map = with_objects(&base, &objs, &present);
        // From the west end of the passage to a room at its east end, north side.
        let (from, to) = ((0.6, 6.0), (27.0, 10.0));
        let mut lp = LivePlanner::new(&map, params, from, to).unwrap();
        let mut robot = from;
        let mut planned = 0;
        for step in 0..25 {
            // Remove or add one object, sometimes two.
            for _ in 0..rng.random_range(1..=2) {
                let k = rng.random_range(0..objs.len());
                present[k] = !present[k];
            }
            map = with_objects(&base, &objs, &present);
            lp.update_map(&map).unwrap();
            let truth = Costmap::from_map(&map, params).unwrap();
            match lp.plan() {
                Ok(plan) => {
                    planned += 1;
                    for c in &plan.cells {
                        assert_ne!(
                            truth.class(*c),
                            CellClass::Blocked,
                            "seed {seed} step {step}"
                        );
                        let v = map.get(i64::from(c.x), i64::from(c.y)).unwrap();
                        assert!(v < params.occupied_percent);
                    }
                    let s = plan.cells[0];
                    let g = *plan.cells.last().unwrap();
                    let reference = astar(&truth, s, g).unwrap();
                    assert!(
                        (plan.cost - reference.path.cost).abs() <= 1e-9,
                        "seed {seed} step {step}"
                    );
                    // Drive a few cells along the plan before the next change.
                    let next = plan.poses[plan.poses.len().min(40) - 1];
                    robot = (next.x, next.y);
                    if lp.move_start(robot).is_err() {
                        unreachable!("a pose of the plan is inside the map");
                    }
                }
                Err(NavError::NoPath { .. }) | Err(NavError::StartBlocked(_)) => {
                    // The objects closed the passage (or landed on the robot): A* must agree.
                    let s = truth.world_to_cell(robot.0, robot.1).unwrap();
                    let g = truth.world_to_cell(to.0, to.1).unwrap();
                    assert!(astar(&truth, s, g).is_err(), "seed {seed} step {step}");
                }
                Err(e) => panic!("seed {seed} step {step}: {e}"),
            }
        }
        assert!(planned > 10, "seed {seed}: only {planned} plans");
    }
}
