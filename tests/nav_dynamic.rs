//! The simulator's `dynamic` scenario on its building (rasterised by `sim::floor_map`): a plan
//! from classroom 1 through the long passage to classroom 6, kept by `LivePlanner` while the
//! scenario's object removals are applied one at a time and the robot drives on, then while
//! the removed objects are put back (seeded order) on a second trip. After every change the
//! plan must cost exactly what A* finds from scratch and never touch a blocked or occupied cell.

use dikslam::nav::{CellClass, CostParams, Costmap, LivePlanner, NavError, Plan, astar};
use dikslam::sim::{ChangeKind, Scenario, ScenarioKind, SimOptions, World, floor_map};
use dikslam::slam::OccupancyMap;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeSet;

const RES_M: f64 = 0.05;
/// Inside classroom 1 and classroom 6 (south of the passage, doors onto it).
const FROM: (f64, f64) = (5.5, -2.0);
const TO: (f64, f64) = (30.5, -2.0);
/// How far the robot drives along the plan between two changes.
const DRIVE_CELLS: usize = 20;

fn map_with(world: &World, present: &BTreeSet<u32>) -> OccupancyMap {
    let mut w = world.clone();
    w.objects.retain(|o| present.contains(&o.id));
    floor_map(&w, RES_M).unwrap()
}

/// The plan costs what A* finds on the true cost map and crosses no blocked or occupied cell.
fn check(plan: &Plan, map: &OccupancyMap, truth: &Costmap, what: &str) {
    for c in &plan.cells {
        assert_ne!(truth.class(*c), CellClass::Blocked, "{what}: blocked {c:?}");
        let v = map.get(i64::from(c.x), i64::from(c.y)).unwrap();
        assert!(v < CostParams::default().occupied_percent, "{what}: {c:?}");
    }
    let reference = astar(truth, plan.cells[0], *plan.cells.last().unwrap()).unwrap();
    assert!(
        (plan.cost - reference.path.cost).abs() <= 1e-9,
        "{what}: D* Lite {} vs A* {}",
        plan.cost,
        reference.path.cost
    );
}

#[test]
fn passage_plan_stays_valid_as_the_dynamic_scenario_removes_and_returns_objects() {
    let params = CostParams::default();
    for seed in [1u64, 2, 3] {
        let opts = SimOptions {
            seed,
            frames: Some(1),
            ..SimOptions::default()
        };
        let run = Scenario::new(ScenarioKind::Dynamic, &opts).unwrap();
        let world = run.world().clone();
        let removed: Vec<u32> = run
            .truth()
            .object_changes
            .iter()
            .filter(|c| c.kind == ChangeKind::Removed)
            .map(|c| c.object_id)
            .collect();
        assert_eq!(removed.len(), 21, "the thesis' 21 removals");
        let mut returned = removed.clone();
        returned.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));

        let mut present: BTreeSet<u32> = world.objects.iter().map(|o| o.id).collect();
        let mut map = map_with(&world, &present);
        let mut lp = LivePlanner::new(&map, params, FROM, TO).unwrap();
        let first = lp.plan().unwrap();
        check(
            &first,
            &map,
            &Costmap::from_map(&map, params).unwrap(),
            "first",
        );
        // Out of classroom 1's door, along the passage, into classroom 6's door.
        assert!(
            first.length_m > 27.0 && first.length_m < 32.0,
            "{}",
            first.length_m
        );
        let in_passage = |p: &dikslam::geometry::Pose2| p.y > 0.0 && p.y < 2.6;
        assert!(
            first
                .poses
                .iter()
                .filter(|p| p.x > 6.0 && p.x < 29.0)
                .all(in_passage)
        );
        let (mut repaired, mut blocked) = (0, 0);
        let mut costs = BTreeSet::new();
        let steps = removed
            .iter()
            .map(|&id| (id, false))
            .chain(returned.iter().map(|&id| (id, true)));
        for (step, (id, back)) in steps.enumerate() {
            let what = format!("seed {seed} step {step} object {id}");
            if back && step == removed.len() {
                // Second trip: the robot starts again from classroom 1.
                lp.move_start(FROM).unwrap();
            }
            if back {
                present.insert(id);
            } else {
                present.remove(&id);
            }
            map = map_with(&world, &present);
            if lp.update_map(&map).unwrap().cost_cells_changed > 0 {
                repaired += 1;
            }
            let truth = Costmap::from_map(&map, params).unwrap();
            match lp.plan() {
                Ok(plan) => {
                    check(&plan, &map, &truth, &what);
                    costs.insert(plan.cost.to_bits());
                    let next = plan.poses[DRIVE_CELLS.min(plan.poses.len() - 1)];
                    lp.move_start((next.x, next.y)).unwrap();
                }
                Err(NavError::StartBlocked(cell)) => {
                    // The object came back onto the robot: A* sees the same blocked start.
                    assert_eq!(truth.class(cell), CellClass::Blocked, "{what}");
                    blocked += 1;
                    lp.move_start(FROM).unwrap();
                    check(&lp.plan().unwrap(), &map, &truth, &what);
                }
                Err(e) => panic!("{what}: {e}"),
            }
        }
        eprintln!(
            "seed {seed}: {repaired} of 42 changes touched the cost map, {} distinct plan \
             costs, {blocked} times an object came back onto the robot",
            costs.len()
        );
        assert_eq!(
            repaired, 42,
            "seed {seed}: every change moves cost-map cells"
        );
        assert!(costs.len() > 10, "seed {seed}: plans hardly changed");
    }
}
