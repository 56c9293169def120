//! Checks of the simulator as a whole: geometry of known views, masks against the lighting,
//! each scenario's ground truth.

use super::world::{
    Lamp, Material, Object, ObjectKind, Opening, OpeningKind, Pattern, Wall, World, Zone, ZoneKind,
};
use super::*;
use crate::geometry::{Pose2, wrap_angle};
use std::collections::BTreeMap;

fn tiny(frames: usize) -> SimOptions {
    SimOptions {
        frames: Some(frames),
        resolution: Resolution {
            width: 32,
            height: 24,
        },
        ..SimOptions::default()
    }
}

fn plain(color: [u8; 3], specular: f64) -> Material {
    Material {
        color,
        pattern: Pattern::Plain,
        specular,
        shininess: 40.0,
    }
}

/// A 8 × 6 m room (x 0..8, y −3..3) with a big south window, one column and one lamp at
/// (lamp_x, 0).
fn room(floor_specular: f64, lamp_x: f64) -> World {
    let mut materials = BTreeMap::new();
    materials.insert("wall".into(), plain([200, 190, 170], 0.0));
    materials.insert("floor".into(), plain([170, 150, 120], floor_specular));
    materials.insert("ceiling".into(), plain([230, 230, 230], 0.0));
    materials.insert("glass".into(), plain([150, 190, 235], 0.0));
    materials.insert("red".into(), plain([180, 40, 40], 0.0));
    let wall = |from: [f64; 2], to: [f64; 2]| Wall {
        from,
        to,
        height_m: None,
        material: "wall".into(),
        right_material: None,
        exterior: true,
        openings: Vec::new(),
        decals: Vec::new(),
    };
    let mut south = wall([0.0, -3.0], [8.0, -3.0]);
    south.openings.push(Opening {
        kind: OpeningKind::Window,
        start_m: 1.0,
        end_m: 7.0,
        bottom_m: 0.3,
        top_m: 2.8,
        material: Some("glass".into()),
    });
    World {
        name: "test room".into(),
        ceiling_height_m: 3.0,
        ambient: 0.3,
        light_colors: LightColors::default(),
        materials,
        zones: vec![Zone {
            name: "room".into(),
            kind: ZoneKind::Hall,
            min: [0.0, -3.0],
            max: [8.0, 3.0],
            floor: "floor".into(),
            ceiling: "ceiling".into(),
        }],
        walls: vec![
            south,
            wall([8.0, -3.0], [8.0, 3.0]),
            wall([8.0, 3.0], [0.0, 3.0]),
            wall([0.0, 3.0], [0.0, -3.0]),
        ],
        lamps: vec![Lamp {
            x_m: lamp_x,
            y_m: 0.0,
            intensity: 6.0,
            range_m: 10.0,
        }],
        objects: vec![Object {
            id: 1,
            kind: ObjectKind::Column,
            zone: "room".into(),
            x_m: 5.0,
            y_m: -1.0,
            yaw_rad: 0.0,
            size_m: [0.5, 0.5],
            height_m: 1.8,
            material: "red".into(),
        }],
        route: vec![[2.0, 0.0], [6.0, 0.0]],
    }
}

fn exact(sun: SunSetting, lamps_on: bool) -> SimOptions {
    SimOptions {
        frames: Some(1),
        depth_noise: false,
        rgb_noise: 0.0,
        sun,
        lamps_on,
        ..SimOptions::default()
    }
}

const NOON: SunSetting = SunSetting::At(SunPosition {
    azimuth_deg: 180.0,
    elevation_deg: 35.0,
});

#[test]
fn a_wall_at_a_known_distance_renders_within_a_millimetre() {
    let run = Scenario::in_world(room(0.0, 5.0), ScenarioKind::Static, &exact(NOON, true)).unwrap();
    let f = run.frames().next().unwrap().unwrap();
    // The robot starts at (2, 0) facing +x; the east wall at x = 8 is a plane 6 m ahead, so
    // every pixel on it has optical depth 6 m exactly.
    assert!(f.base_truth.distance(&Pose2::new(2.0, 0.0, 0.0)) < 1e-12);
    let depth = f.frame.depth.unwrap();
    let cam = run.sensor_config().camera;
    let row = (cam.cy.round() as u32).saturating_sub(20);
    let mut seen = 0;
    for u in 0..cam.width {
        if let Some(z) = depth.depth_m(u, row) {
            let xn = (f64::from(u) - cam.cx) / cam.fx;
            let y_hit = -xn * 6.0;
            // The column at (5, −1), 3 m ahead, hides xn in [0.25, 0.42].
            if y_hit.abs() < 2.9 && (xn - 0.333).abs() > 0.12 {
                assert!((f64::from(z) - 6.0).abs() < 1e-3, "u {u}: {z}");
                seen += 1;
            }
        }
    }
    assert!(seen > 150, "{seen}");
}

#[test]
fn frame_poses_follow_the_route_and_odometry_starts_at_identity() {
    let run = Scenario::new(ScenarioKind::Static, &tiny(12)).unwrap();
    let frames: Vec<SimFrame> = run.frames().map(|f| f.unwrap()).collect();
    assert_eq!(frames.len(), 12);
    let first = &frames[0];
    assert!(first.base_truth.distance(&Pose2::new(2.0, 1.3, 0.0)) < 1e-12);
    let t = first.camera_truth.translation;
    assert!((t.x - 2.0).abs() < 1e-12 && (t.y - 1.3).abs() < 1e-12 && (t.z - 0.5).abs() < 1e-12);
    assert_eq!(first.frame.odometry.unwrap().pose, Pose2::identity());
    for (i, f) in frames.iter().enumerate() {
        assert_eq!(f.frame.stamp, i as f64 / 10.0);
        let p = run.route().pose_at(i as f64 / 10.0);
        assert!(f.base_truth.distance(&p) < 1e-12);
        let odo = f.frame.odometry.unwrap().pose;
        assert!(odo.distance(&first.base_truth.between(&p)) < 0.01);
    }
    // The robot accelerates east along the passage: it has moved, but not faster than 0.55 m/s.
    let moved = frames[11].base_truth.x - 2.0;
    assert!(moved > 0.05 && moved < 0.55 * 1.1, "{moved}");
}

#[test]
fn skipping_frames_gives_the_frames_a_full_pass_gives() {
    let run = Scenario::new(ScenarioKind::Static, &tiny(9)).unwrap();
    let all: Vec<SimFrame> = run.frames().map(|f| f.unwrap()).collect();
    let picked: Vec<SimFrame> = run.frames().step_by(4).map(|f| f.unwrap()).collect();
    assert_eq!(picked.len(), 3);
    for (p, i) in picked.iter().zip([0, 4, 8]) {
        let f = &all[i];
        assert_eq!(p.index, i);
        assert_eq!(p.frame.odometry, f.frame.odometry);
        assert_eq!(p.frame.rgb, f.frame.rgb);
        assert_eq!(p.frame.depth, f.frame.depth);
        assert_eq!(p.shadow_mask, f.shadow_mask);
    }
    assert!(run.frames().nth(9).is_none());
}

#[test]
fn sun_shadow_pixels_get_no_sun_and_a_sunless_scene_has_no_shadow() {
    let world = room(0.0, 5.0);
    let base = Pose2::new(2.0, 0.5, -0.5);
    let sun_only =
        Scenario::in_world(world.clone(), ScenarioKind::Static, &exact(NOON, false)).unwrap();
    let dark = Scenario::in_world(
        world.clone(),
        ScenarioKind::Static,
        &exact(SunSetting::Off, false),
    )
    .unwrap();
    let with_sun = sun_only.render_view(0, &base);
    let without = dark.render_view(0, &base);
    assert!(without.shadow.iter().all(|&m| m == 0));
    let masked: Vec<usize> = (0..with_sun.shadow.len())
        .filter(|&i| with_sun.shadow[i] > 0)
        .collect();
    assert!(masked.len() > 100, "{}", masked.len());
    // Where the sun is blocked it adds nothing; elsewhere on the floor it lights a patch.
    for &i in &masked {
        assert_eq!(
            with_sun.rgb[3 * i..3 * i + 3],
            without.rgb[3 * i..3 * i + 3],
            "pixel {i}"
        );
    }
    let lit = (0..with_sun.shadow.len())
        .filter(|&i| with_sun.shadow[i] == 0 && with_sun.rgb[3 * i] > without.rgb[3 * i] + 40)
        .count();
    assert!(lit > 500, "{lit}");
    // A shadow loses intensity against the lit floor around it, and is bluer: it is lit by the
    // bluish ambient alone, the floor beside it mostly by the warm sun.
    let mean = |idx: &mut dyn Iterator<Item = usize>| {
        let (mut s, mut n) = ([0.0; 3], 0.0);
        for i in idx {
            for (acc, v) in s.iter_mut().zip(&with_sun.rgb[3 * i..3 * i + 3]) {
                *acc += f64::from(*v);
            }
            n += 1.0;
        }
        s.map(|v| v / n)
    };
    let floor_lit: Vec<usize> = (0..with_sun.shadow.len())
        .filter(|&i| {
            let px = &with_sun.rgb[3 * i..3 * i + 3];
            with_sun.shadow[i] == 0
                && px[0] > without.rgb[3 * i] + 40
                && f64::from(px[1]) > 0.6 * f64::from(px[0])
        })
        .collect();
    let s = mean(&mut masked.iter().copied());
    let l = mean(&mut floor_lit.iter().copied());
    assert!(s.iter().sum::<f64>() < 0.7 * l.iter().sum::<f64>());
    let ratio = |c: [f64; 3]| (c[1] / c[0], c[2] / c[0]);
    let (rs, rl) = (ratio(s), ratio(l));
    let [ambient, sun, _] = LightColors::default().normalised();
    // Blue over red grows by at least half the tint ratio ambient/sun (the lit floor also
    // gets ambient); green over red changes less than blue over red.
    let tint_gain = (ambient[2] / ambient[0]) / (sun[2] / sun[0]);
    assert!(
        rs.1 / rl.1 > 1.0 + 0.5 * (tint_gain - 1.0) && (rs.0 / rl.0 - 1.0) < (rs.1 / rl.1 - 1.0),
        "{rs:?} {rl:?}"
    );
}

/// With white lights a shadow keeps the hue of the lit floor around it.
#[test]
fn white_lights_keep_a_shadows_hue() {
    let mut world = room(0.0, 5.0);
    world.light_colors = LightColors::WHITE;
    let base = Pose2::new(2.0, 0.5, -0.5);
    let render = |sun| {
        Scenario::in_world(world.clone(), ScenarioKind::Static, &exact(sun, false))
            .unwrap()
            .render_view(0, &base)
    };
    let (with_sun, without) = (render(NOON), render(SunSetting::Off));
    let mean = |pick: &dyn Fn(usize) -> bool| {
        let (mut s, mut n) = ([0.0; 3], 0.0);
        for i in (0..with_sun.shadow.len()).filter(|&i| pick(i)) {
            for (acc, v) in s.iter_mut().zip(&with_sun.rgb[3 * i..3 * i + 3]) {
                *acc += f64::from(*v);
            }
            n += 1.0;
        }
        assert!(n > 100.0, "{n}");
        s.map(|v| v / n)
    };
    let s = mean(&|i| with_sun.shadow[i] > 0);
    let l = mean(&|i| {
        let px = &with_sun.rgb[3 * i..3 * i + 3];
        with_sun.shadow[i] == 0
            && px[0] > without.rgb[3 * i] + 40
            && f64::from(px[1]) > 0.6 * f64::from(px[0])
    });
    let ratio = |c: [f64; 3]| (c[1] / c[0], c[2] / c[0]);
    let (rs, rl) = (ratio(s), ratio(l));
    assert!(
        (rs.0 - rl.0).abs() < 0.05 && (rs.1 - rl.1).abs() < 0.05,
        "{rs:?} {rl:?}"
    );
}

#[test]
fn lamp_shadows_are_blocked_lamp_light() {
    let world = room(0.0, 5.0);
    let base = Pose2::new(2.5, 0.2, -0.6);
    let on = Scenario::in_world(
        world.clone(),
        ScenarioKind::Static,
        &exact(SunSetting::Off, true),
    )
    .unwrap();
    let off =
        Scenario::in_world(world, ScenarioKind::Static, &exact(SunSetting::Off, false)).unwrap();
    let a = on.render_view(0, &base);
    let b = off.render_view(0, &base);
    let masked: Vec<usize> = (0..a.shadow.len()).filter(|&i| a.shadow[i] > 0).collect();
    assert!(masked.len() > 50, "{}", masked.len());
    // The room's only lamp is blocked there, so those pixels look as if it were off.
    for &i in &masked {
        assert_eq!(a.rgb[3 * i..3 * i + 3], b.rgb[3 * i..3 * i + 3]);
    }
}

#[test]
fn highlights_are_the_specular_term_and_matte_floors_have_none() {
    // A level camera 0.5 m up sees the floor from 1.09 m on; the lamp's mirror point is at
    // 0.5/3.45 of the way to it, so the lamp stands 7.6 m ahead.
    let base = Pose2::new(0.2, 0.0, 0.0);
    let opts = exact(SunSetting::Off, true);
    let glossy = Scenario::in_world(room(0.6, 7.8), ScenarioKind::Static, &opts).unwrap();
    let matte = Scenario::in_world(room(0.0, 7.8), ScenarioKind::Static, &opts).unwrap();
    let g = glossy.render_view(0, &base);
    let m = matte.render_view(0, &base);
    assert!(m.highlight.iter().all(|&v| v == 0));
    let masked: Vec<usize> = (0..g.highlight.len())
        .filter(|&i| g.highlight[i] > 0)
        .collect();
    assert!(masked.len() > 30, "{}", masked.len());
    for &i in &masked {
        for c in 0..3 {
            let (gv, mv) = (g.rgb[3 * i + c], m.rgb[3 * i + c]);
            // +51 levels (the threshold, on the tint's weakest channel) unless it clips.
            assert!(
                gv == 255 || i32::from(gv) - i32::from(mv) >= 50,
                "pixel {i}: {gv} vs {mv}"
            );
        }
    }
}

#[test]
fn the_default_world_has_the_thesis_object_split() {
    let w = default_world();
    let count = |kind: ZoneKind| {
        w.objects
            .iter()
            .filter(|o| w.zones.iter().any(|z| z.name == o.zone && z.kind == kind))
            .count()
    };
    assert_eq!(w.objects.len(), 35);
    assert_eq!(count(ZoneKind::ShortPassage), 5);
    assert_eq!(count(ZoneKind::LongPassage), 14);
    assert_eq!(count(ZoneKind::Hall), 8);
    for z in w.zones.iter().filter(|z| z.kind == ZoneKind::Corner) {
        assert_eq!(
            w.objects.iter().filter(|o| o.zone == z.name).count(),
            2,
            "{}",
            z.name
        );
    }
    assert_eq!(
        w.zones
            .iter()
            .filter(|z| z.kind == ZoneKind::Classroom)
            .count(),
        6
    );
    assert_eq!(
        w.zones
            .iter()
            .filter(|z| z.kind == ZoneKind::Office)
            .count(),
        3
    );
    assert_eq!(World::from_json(&w.to_json().unwrap()).unwrap(), w);
}

#[test]
fn kidnaps_jump_far_and_odometry_reports_no_motion_across_them() {
    let run = Scenario::new(ScenarioKind::Kidnap, &tiny(60)).unwrap();
    let truth = run.truth();
    assert_eq!(truth.kidnaps.len(), 3);
    let frames: Vec<SimFrame> = run.frames().map(|f| f.unwrap()).collect();
    let mut last = 0;
    for k in &truth.kidnaps {
        assert!(k.frame_index > last);
        last = k.frame_index;
        assert!((k.stamp - k.frame_index as f64 / 10.0).abs() < 1e-12);
        assert!(k.before.distance(&k.after) > 6.0);
        let (a, b) = (&frames[k.frame_index - 1], &frames[k.frame_index]);
        assert!(a.base_truth.distance(&k.before) < 1e-9);
        assert!(b.base_truth.distance(&k.after) < 1e-9);
        assert_eq!(a.frame.odometry, b.frame.odometry);
    }
    // Between kidnaps odometry keeps moving with the robot.
    let (a, b) = (&frames[1], &frames[2]);
    if !truth.kidnaps.iter().any(|k| k.frame_index == 2) {
        let moved = a
            .frame
            .odometry
            .unwrap()
            .pose
            .distance(&b.frame.odometry.unwrap().pose);
        assert!((moved - a.base_truth.distance(&b.base_truth)).abs() < 0.005);
    }
}

#[test]
fn dynamic_removes_21_objects_as_in_the_thesis() {
    let run = Scenario::new(ScenarioKind::Dynamic, &tiny(5)).unwrap();
    let truth = run.truth();
    assert_eq!(truth.object_changes.len(), 21);
    assert!(
        truth
            .object_changes
            .iter()
            .all(|c| c.kind == ChangeKind::Removed)
    );
    let w = run.world();
    let per_kind = |kind: ZoneKind| {
        truth
            .object_changes
            .iter()
            .filter(|c| w.zones.iter().any(|z| z.name == c.zone && z.kind == kind))
            .count()
    };
    assert_eq!(per_kind(ZoneKind::ShortPassage), 3);
    assert_eq!(per_kind(ZoneKind::LongPassage), 10);
    assert_eq!(per_kind(ZoneKind::Hall), 4);
    for z in w.zones.iter().filter(|z| z.kind == ZoneKind::Corner) {
        assert_eq!(
            truth
                .object_changes
                .iter()
                .filter(|c| c.zone == z.name)
                .count(),
            1
        );
    }
    // The change comes at the start of pass two, after these 5 frames.
    let change = &truth.object_changes[0];
    assert!((change.stamp - truth.route_duration_s).abs() < 0.1);
    assert_eq!(change.frame_index, None);
    let full = Scenario::new(ScenarioKind::Dynamic, &SimOptions::default()).unwrap();
    let at = full.truth().object_changes[0].frame_index.unwrap();
    assert_eq!(full.world_at(at - 1).objects.len(), 35);
    assert_eq!(full.world_at(at).objects.len(), 14);
    assert!(full.len() >= 2 * (truth.route_duration_s * 10.0) as usize);
    let other = Scenario::new(ScenarioKind::Dynamic, &SimOptions { seed: 9, ..tiny(5) }).unwrap();
    let ids = |t: &ScenarioTruth| {
        t.object_changes
            .iter()
            .map(|c| c.object_id)
            .collect::<Vec<_>>()
    };
    assert_ne!(ids(truth), ids(other.truth()));
}

#[test]
fn sessions_differ_in_sun_objects_and_start() {
    let (one, two) = Scenario::sessions(&tiny(3)).unwrap();
    let (a, b) = (one.truth(), two.truth());
    assert_eq!((a.session, b.session), (1, 2));
    assert_ne!(a.lighting.sun, b.lighting.sun);
    assert!(a.object_changes.is_empty());
    let removed = b
        .object_changes
        .iter()
        .filter(|c| c.kind == ChangeKind::Removed)
        .count();
    let added = b
        .object_changes
        .iter()
        .filter(|c| c.kind == ChangeKind::Added)
        .count();
    assert!(removed >= 4 && removed == added, "{removed} {added}");
    assert!(a.start_pose.distance(&b.start_pose) > 3.0);
    let f = two.frames().next().unwrap().unwrap();
    assert_eq!(f.frame.odometry.unwrap().pose, Pose2::identity());
    assert!(f.base_truth.distance(&b.start_pose) < 1e-9);
    assert!(wrap_angle(f.base_truth.theta - b.start_pose.theta).abs() < 1e-9);
}

#[test]
fn session_kidnaps_happen_in_the_second_run_only_and_leave_the_rest_as_it_was() {
    let plain = Scenario::sessions(&tiny(40)).unwrap();
    let opts = SimOptions {
        session_kidnaps: 1,
        ..tiny(40)
    };
    let (one, two) = Scenario::sessions(&opts).unwrap();
    assert!(one.truth().kidnaps.is_empty());
    assert_eq!(one.truth(), plain.0.truth());
    let k = &two.truth().kidnaps;
    assert_eq!(k.len(), 1);
    assert!(k[0].before.distance(&k[0].after) > 6.0);
    assert!(
        k[0].frame_index >= 12 && k[0].frame_index < 28,
        "{}",
        k[0].frame_index
    );
    // Same start, same object moves: only the kidnap differs.
    assert_eq!(two.truth().start_pose, plain.1.truth().start_pose);
    assert_eq!(two.truth().object_changes, plain.1.truth().object_changes);
    assert!(two.base_truth(k[0].frame_index).distance(&k[0].after) < 1e-9);
}

#[test]
fn illumination_defaults_to_ten_percent_and_brightens_the_image() {
    let opts = SimOptions {
        rgb_noise: 0.0,
        ..tiny(1)
    };
    let noisy = Scenario::new(ScenarioKind::Illumination, &opts).unwrap();
    let clean = Scenario::new(ScenarioKind::Static, &opts).unwrap();
    let l = &noisy.truth().lighting;
    assert_eq!(l.noise_pct, 10.0);
    assert!((l.brightness - 25.5).abs() < 1e-9 && (l.contrast - 1.1).abs() < 1e-12);
    let a = noisy.frames().next().unwrap().unwrap().frame.rgb.unwrap();
    let b = clean.frames().next().unwrap().unwrap().frame.rgb.unwrap();
    let p = noise::Photometric::from_noise_pct(10.0);
    assert!(
        a.as_raw()
            .iter()
            .zip(b.as_raw())
            .all(|(x, y)| *x == p.apply(*y))
    );
}

#[test]
fn bad_options_and_worlds_are_refused() {
    let bad = SimOptions {
        rate_hz: 0.0,
        ..SimOptions::default()
    };
    assert!(matches!(
        Scenario::new(ScenarioKind::Static, &bad),
        Err(SimError::Options(_))
    ));
    assert!(matches!(World::from_json("{}"), Err(SimError::World(_))));
    let mut w = room(0.0, 5.0);
    w.walls[0].material = "nope".into();
    assert!(matches!(
        Scenario::in_world(w, ScenarioKind::Static, &SimOptions::default()),
        Err(SimError::World(_))
    ));
    assert!("nowhere".parse::<ScenarioKind>().is_err());
    assert!("100x100".parse::<Resolution>().is_err());
}
