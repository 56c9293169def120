//! The built-in world: one floor after the thesis' test building. Six classrooms (south, sunny
//! windows), three offices with closed doors, a hall used as a cafeteria, a 38 m long passage, a
//! 12 m short passage and four corners (west and north: staircases; junction and east: lifts).
//! 35 objects: 5 in the short passage, 14 in the long passage, 8 in the hall, 2 per corner.

use super::world::{
    Decal, Lamp, LightColors, Material, Object, ObjectKind, Opening, OpeningKind, Pattern, Side,
    Wall, World, Zone, ZoneKind,
};
use std::collections::BTreeMap;

/// Ceiling height of the default building.
const CEILING_M: f64 = 3.0;

/// The default building (see the module doc and docs/world-format.md).
pub fn default_world() -> World {
    let mut w = World {
        name: "dikslam default building".into(),
        ceiling_height_m: CEILING_M,
        ambient: 0.34,
        light_colors: LightColors::default(),
        materials: materials(),
        zones: zones(),
        walls: Vec::new(),
        lamps: Vec::new(),
        objects: objects(),
        route: route(),
    };
    add_walls(&mut w.walls);
    add_lamps(&mut w.lamps);
    w
}

fn mat(color: [u8; 3], pattern: Pattern, specular: f64, shininess: f64) -> Material {
    Material {
        color,
        pattern,
        specular,
        shininess,
    }
}

fn paint(color: [u8; 3]) -> Material {
    mat(
        color,
        Pattern::Noise {
            amount: 0.04,
            scale_m: 0.35,
        },
        0.0,
        10.0,
    )
}

fn tiles(color: [u8; 3], size_m: f64, specular: f64) -> Material {
    mat(
        color,
        Pattern::Tiles {
            size_m,
            grout: [color[0] / 2, color[1] / 2, color[2] / 2],
            jitter: 0.06,
        },
        specular,
        60.0,
    )
}

fn materials() -> BTreeMap<String, Material> {
    let text = |bg: [u8; 3], ink: [u8; 3]| mat(bg, Pattern::Text { ink, line_m: 0.06 }, 0.0, 10.0);
    let entries = [
        ("ceiling", tiles([228, 226, 220], 0.6, 0.0)),
        ("corridor_floor", tiles([176, 168, 150], 0.4, 0.55)),
        ("hall_floor", tiles([168, 120, 92], 0.5, 0.6)),
        ("classroom_floor", tiles([140, 150, 160], 0.33, 0.25)),
        ("office_floor", tiles([120, 110, 100], 0.5, 0.1)),
        ("corner_floor", tiles([150, 150, 150], 0.6, 0.5)),
        ("wall_cream", paint([214, 204, 178])),
        ("wall_white", paint([222, 222, 218])),
        ("wall_green", paint([150, 188, 150])),
        ("wall_blue", paint([150, 170, 205])),
        ("wall_peach", paint([226, 180, 150])),
        ("wall_grey", paint([170, 170, 172])),
        ("exterior", paint([200, 200, 196])),
        ("door_red", mat([170, 45, 40], Pattern::Plain, 0.2, 30.0)),
        ("door_blue", mat([40, 70, 160], Pattern::Plain, 0.2, 30.0)),
        (
            "door_yellow",
            mat([210, 170, 40], Pattern::Plain, 0.2, 30.0),
        ),
        ("door_green", mat([40, 130, 70], Pattern::Plain, 0.2, 30.0)),
        ("door_wood", mat([150, 100, 60], Pattern::Plain, 0.1, 20.0)),
        (
            "lift_steel",
            mat([175, 180, 185], Pattern::Plain, 0.7, 80.0),
        ),
        ("glass", mat([150, 190, 235], Pattern::Plain, 0.0, 10.0)),
        (
            "poster_a",
            mat(
                [220, 60, 50],
                Pattern::Stripes {
                    height_m: 0.12,
                    color2: [250, 220, 60],
                },
                0.1,
                30.0,
            ),
        ),
        (
            "poster_b",
            mat(
                [40, 120, 190],
                Pattern::Stripes {
                    height_m: 0.2,
                    color2: [240, 240, 240],
                },
                0.1,
                30.0,
            ),
        ),
        ("sign_white", text([240, 240, 235], [30, 30, 40])),
        ("sign_exit", text([30, 150, 70], [240, 250, 240])),
        (
            "notice_board",
            mat(
                [170, 130, 80],
                Pattern::Stripes {
                    height_m: 0.15,
                    color2: [235, 235, 225],
                },
                0.0,
                10.0,
            ),
        ),
        ("blackboard", mat([35, 70, 50], Pattern::Plain, 0.15, 20.0)),
        ("cardboard", mat([180, 140, 90], Pattern::Plain, 0.0, 10.0)),
        ("plastic_red", mat([190, 40, 40], Pattern::Plain, 0.5, 50.0)),
        (
            "plastic_blue",
            mat([40, 80, 190], Pattern::Plain, 0.5, 50.0),
        ),
        ("metal", mat([160, 165, 170], Pattern::Plain, 0.8, 90.0)),
        ("wood", mat([160, 110, 70], Pattern::Plain, 0.3, 40.0)),
        ("fabric", mat([90, 60, 120], Pattern::Plain, 0.0, 10.0)),
    ];
    entries
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
}

fn zone(name: &str, kind: ZoneKind, min: [f64; 2], max: [f64; 2], floor: &str) -> Zone {
    Zone {
        name: name.into(),
        kind,
        min,
        max,
        floor: floor.into(),
        ceiling: "ceiling".into(),
    }
}

fn zones() -> Vec<Zone> {
    use ZoneKind::*;
    let mut z = vec![
        zone("corner_w", Corner, [0.0, 0.0], [3.0, 2.6], "corner_floor"),
        zone("corner_j", Corner, [33.0, 0.0], [35.6, 2.6], "corner_floor"),
        zone("corner_e", Corner, [41.0, 0.0], [44.0, 2.6], "corner_floor"),
        zone(
            "corner_n",
            Corner,
            [33.0, 14.6],
            [35.6, 17.2],
            "corner_floor",
        ),
        zone(
            "long_passage",
            LongPassage,
            [3.0, 0.0],
            [41.0, 2.6],
            "corridor_floor",
        ),
        zone(
            "short_passage",
            ShortPassage,
            [33.0, 2.6],
            [35.6, 14.6],
            "corridor_floor",
        ),
        zone("hall", Hall, [15.0, 2.6], [33.0, 14.6], "hall_floor"),
    ];
    for i in 0..6 {
        let x0 = 3.0 + 5.0 * f64::from(i);
        z.push(zone(
            &format!("classroom_{}", i + 1),
            Classroom,
            [x0, -7.0],
            [x0 + 5.0, 0.0],
            "classroom_floor",
        ));
    }
    for i in 0..3 {
        let x0 = 3.0 + 4.0 * f64::from(i);
        z.push(zone(
            &format!("office_{}", i + 1),
            Office,
            [x0, 2.6],
            [x0 + 4.0, 8.6],
            "office_floor",
        ));
    }
    z
}

fn wall(from: [f64; 2], to: [f64; 2], material: &str, exterior: bool) -> Wall {
    Wall {
        from,
        to,
        height_m: None,
        material: material.into(),
        right_material: None,
        exterior,
        openings: Vec::new(),
        decals: Vec::new(),
    }
}

fn two_sided(from: [f64; 2], to: [f64; 2], left: &str, right: &str) -> Wall {
    Wall {
        right_material: Some(right.into()),
        ..wall(from, to, left, false)
    }
}

fn opening(kind: OpeningKind, start: f64, end: f64, top: f64, material: Option<&str>) -> Opening {
    let bottom = if kind == OpeningKind::Window {
        0.9
    } else {
        0.0
    };
    Opening {
        kind,
        start_m: start,
        end_m: end,
        bottom_m: bottom,
        top_m: top,
        material: material.map(str::to_string),
    }
}

fn window(start: f64, end: f64) -> Opening {
    opening(OpeningKind::Window, start, end, 2.5, Some("glass"))
}

fn decal(start: f64, end: f64, bottom: f64, top: f64, material: &str, side: Side) -> Decal {
    Decal {
        start_m: start,
        end_m: end,
        bottom_m: bottom,
        top_m: top,
        material: material.into(),
        side,
    }
}

fn add_walls(walls: &mut Vec<Wall>) {
    use OpeningKind::*;
    use Side::*;
    let class_colours = [
        "wall_green",
        "wall_blue",
        "wall_peach",
        "wall_white",
        "wall_green",
        "wall_blue",
    ];
    // Long passage, south wall (y = 0), walked west → east: left = passage, right = classrooms.
    for i in 0..6 {
        let x0 = 3.0 + 5.0 * i as f64;
        let mut w = two_sided([x0, 0.0], [x0 + 5.0, 0.0], "wall_cream", class_colours[i]);
        w.openings.push(opening(OpenDoor, 1.0, 2.0, 2.1, None));
        w.decals
            .push(decal(2.15, 2.45, 1.4, 1.6, "sign_white", Left));
        if i % 2 == 0 {
            w.decals.push(decal(3.0, 3.7, 1.0, 1.9, "poster_a", Left));
        } else {
            w.decals
                .push(decal(2.9, 4.4, 0.9, 1.8, "notice_board", Left));
        }
        walls.push(w);
        // Classroom side walls, the south windows and a blackboard on the east wall.
        let mut south = wall([x0 + 5.0, -7.0], [x0, -7.0], class_colours[i], true);
        south.openings.push(window(0.8, 2.2));
        south.openings.push(window(2.8, 4.2));
        walls.push(south);
        let mut east = two_sided(
            [x0 + 5.0, 0.0],
            [x0 + 5.0, -7.0],
            class_colours[(i + 1) % 6],
            class_colours[i],
        );
        east.exterior = i == 5;
        east.decals
            .push(decal(2.0, 5.0, 0.9, 2.0, "blackboard", Right));
        walls.push(east);
    }
    walls.push(wall([3.0, -7.0], [3.0, 0.0], "wall_green", true));
    // East part of the passage: a sunny south window, the lift in the junction corner.
    let mut se = wall([33.0, 0.0], [44.0, 0.0], "wall_cream", true);
    se.openings
        .push(opening(ClosedDoor, 0.7, 2.0, 2.2, Some("lift_steel")));
    se.decals
        .push(decal(2.1, 2.35, 1.1, 1.4, "sign_white", Left));
    se.openings.push(window(4.0, 6.0));
    se.decals.push(decal(7.5, 8.5, 1.0, 1.8, "poster_b", Left));
    walls.push(se);
    let mut east_end = wall([44.0, 0.0], [44.0, 2.6], "wall_grey", true);
    east_end
        .decals
        .push(decal(0.5, 2.1, 0.9, 1.9, "notice_board", Left));
    walls.push(east_end);
    let mut ne = wall([44.0, 2.6], [35.6, 2.6], "wall_cream", true);
    ne.openings
        .push(opening(ClosedDoor, 1.0, 2.4, 2.2, Some("lift_steel")));
    ne.openings.push(window(4.0, 6.0));
    walls.push(ne);
    // West corner: the staircase door.
    walls.push(wall([0.0, 0.0], [3.0, 0.0], "wall_grey", true));
    let mut west = wall([0.0, 2.6], [0.0, 0.0], "wall_grey", true);
    west.openings
        .push(opening(ClosedDoor, 0.8, 1.8, 2.1, Some("door_green")));
    west.decals
        .push(decal(0.9, 1.7, 2.25, 2.5, "sign_exit", Left));
    walls.push(west);
    walls.push(wall([3.0, 2.6], [0.0, 2.6], "wall_grey", true));
    // Offices: closed coloured doors with signs on the passage's north wall.
    let doors = ["door_red", "door_blue", "door_yellow"];
    for (i, door) in doors.iter().enumerate() {
        let x0 = 3.0 + 4.0 * i as f64;
        let mut w = two_sided([x0 + 4.0, 2.6], [x0, 2.6], "wall_peach", "wall_white");
        w.openings
            .push(opening(ClosedDoor, 1.6, 2.5, 2.1, Some(door)));
        w.decals
            .push(decal(2.6, 2.95, 1.35, 1.6, "sign_white", Left));
        if i == 1 {
            w.decals.push(decal(0.2, 1.2, 0.9, 1.7, "poster_b", Left));
        }
        walls.push(w);
        walls.push(wall([x0 + 4.0, 8.6], [x0, 8.6], "wall_white", true));
        if i > 0 {
            walls.push(wall([x0, 2.6], [x0, 8.6], "wall_white", false));
        }
    }
    walls.push(wall([3.0, 2.6], [3.0, 8.6], "wall_white", true));
    // Hall: two wide openings to the passage, windows north and west, a door to the short passage.
    let mut hs = two_sided([33.0, 2.6], [15.0, 2.6], "wall_white", "wall_cream");
    hs.openings.push(opening(OpenDoor, 3.0, 6.0, 2.4, None));
    hs.openings.push(opening(OpenDoor, 12.0, 15.0, 2.4, None));
    hs.decals
        .push(decal(7.0, 10.0, 1.0, 2.0, "poster_a", Right));
    hs.decals
        .push(decal(7.0, 9.5, 0.9, 1.9, "notice_board", Left));
    walls.push(hs);
    let mut hw = two_sided([15.0, 2.6], [15.0, 8.6], "wall_white", "wall_white");
    hw.decals.push(decal(1.0, 4.0, 1.0, 2.2, "poster_b", Right));
    walls.push(hw);
    let mut hwx = wall([15.0, 8.6], [15.0, 14.6], "wall_white", true);
    hwx.openings.push(window(1.0, 2.8));
    hwx.openings.push(window(3.4, 5.2));
    walls.push(hwx);
    let mut hn = wall([15.0, 14.6], [33.0, 14.6], "wall_white", true);
    for k in 0..4 {
        let s = 1.5 + 4.5 * f64::from(k);
        hn.openings.push(window(s, s + 2.0));
    }
    walls.push(hn);
    let mut he = two_sided([33.0, 14.6], [33.0, 2.6], "wall_white", "wall_blue");
    he.openings.push(opening(OpenDoor, 1.6, 3.6, 2.2, None));
    he.decals
        .push(decal(5.0, 8.0, 0.9, 1.9, "notice_board", Right));
    walls.push(he);
    // Short passage: east windows, then the north corner with the second staircase.
    let mut se2 = wall([35.6, 2.6], [35.6, 14.6], "wall_blue", true);
    se2.openings.push(window(2.4, 3.9));
    se2.openings.push(window(6.4, 7.9));
    se2.decals
        .push(decal(9.0, 10.2, 1.0, 1.8, "poster_a", Left));
    walls.push(se2);
    walls.push(wall([35.6, 14.6], [35.6, 17.2], "wall_grey", true));
    let mut north = wall([35.6, 17.2], [33.0, 17.2], "wall_grey", true);
    north
        .openings
        .push(opening(ClosedDoor, 0.8, 1.8, 2.1, Some("door_green")));
    north
        .decals
        .push(decal(0.9, 1.7, 2.25, 2.5, "sign_exit", Left));
    walls.push(north);
    walls.push(wall([33.0, 17.2], [33.0, 14.6], "wall_grey", true));
}

fn add_lamps(lamps: &mut Vec<Lamp>) {
    let mut lamp = |x: f64, y: f64| {
        lamps.push(Lamp {
            x_m: x,
            y_m: y,
            intensity: 3.2,
            range_m: 8.0,
        })
    };
    for k in 0..11 {
        lamp(2.0 + 4.0 * f64::from(k), 1.3);
    }
    for i in 0..6 {
        let xc = 5.5 + 5.0 * f64::from(i);
        lamp(xc, -2.3);
        lamp(xc, -5.2);
    }
    for ix in 0..3 {
        for iy in 0..3 {
            lamp(18.0 + 6.0 * f64::from(ix), 5.0 + 4.0 * f64::from(iy));
        }
    }
    for k in 0..3 {
        lamp(34.3, 5.0 + 4.0 * f64::from(k));
    }
    lamp(34.3, 15.9);
}

fn obj(id: u32, kind: ObjectKind, zone: &str, x: f64, y: f64, material: &str) -> Object {
    let (size_m, height_m) = match kind {
        ObjectKind::Box => ([0.6, 0.45], 0.6),
        ObjectKind::Table => ([1.2, 0.8], 0.75),
        ObjectKind::Bin => ([0.4, 0.4], 0.7),
        ObjectKind::Cylinder => ([0.5, 0.5], 1.0),
        ObjectKind::Column => ([0.45, 0.45], 1.75),
    };
    Object {
        id,
        kind,
        zone: zone.into(),
        x_m: x,
        y_m: y,
        yaw_rad: 0.0,
        size_m,
        height_m,
        material: material.into(),
    }
}

fn objects() -> Vec<Object> {
    use ObjectKind::*;
    let mut v = Vec::new();
    let mut id = 0;
    let mut add = |kind, zone: &str, x, y, m: &str| {
        id += 1;
        v.push(obj(id, kind, zone, x, y, m));
    };
    // Long passage: 7 along the north wall, 7 along the south wall, clear of every door.
    let north = [
        (6.2, Box, "cardboard"),
        (10.3, Bin, "plastic_blue"),
        (14.2, Column, "fabric"),
        (16.5, Cylinder, "plastic_red"),
        (23.5, Box, "cardboard"),
        (25.5, Bin, "metal"),
        (31.5, Table, "wood"),
    ];
    for (x, k, m) in north {
        let y = if k == Table { 2.15 } else { 2.3 };
        add(k, "long_passage", x, y, m);
    }
    let south = [
        (6.5, Bin, "metal"),
        (11.5, Box, "cardboard"),
        (16.5, Column, "fabric"),
        (21.5, Cylinder, "plastic_blue"),
        (26.5, Table, "wood"),
        (31.5, Bin, "plastic_red"),
        (37.0, Column, "fabric"),
    ];
    for (x, k, m) in south {
        let y = if k == Table { 0.45 } else { 0.3 };
        add(k, "long_passage", x, y, m);
    }
    // Short passage: 5 along its walls.
    add(Box, "short_passage", 33.35, 4.0, "cardboard");
    add(Column, "short_passage", 35.3, 5.8, "fabric");
    add(Bin, "short_passage", 33.3, 7.5, "metal");
    add(Cylinder, "short_passage", 35.3, 9.6, "plastic_red");
    add(Box, "short_passage", 35.3, 13.5, "cardboard");
    // Hall (cafeteria): tables and a bin.
    for (x, y) in [
        (18.0, 11.0),
        (22.0, 12.5),
        (26.0, 13.0),
        (28.0, 9.0),
        (30.0, 6.0),
        (24.0, 5.0),
        (17.5, 8.0),
    ] {
        add(Table, "hall", x, y, "wood");
    }
    add(Bin, "hall", 31.5, 3.5, "metal");
    // Two at each corner.
    add(Box, "corner_w", 0.45, 0.35, "cardboard");
    add(Bin, "corner_w", 0.35, 2.25, "plastic_blue");
    add(Cylinder, "corner_j", 35.2, 0.35, "plastic_red");
    add(Box, "corner_j", 33.35, 0.3, "cardboard");
    add(Column, "corner_e", 43.6, 0.4, "fabric");
    add(Bin, "corner_e", 43.65, 2.25, "metal");
    add(Box, "corner_n", 33.45, 16.8, "cardboard");
    add(Bin, "corner_n", 35.2, 16.85, "plastic_blue");
    v
}

/// The route: the west corner, east along the long passage into each classroom and out, the
/// east corner, north up the short passage to its corner, through the hall and back west along
/// the passage to the start (a loop that closes over the passage's west half).
fn route() -> Vec<[f64; 2]> {
    let mut r = vec![[2.0, 1.3]];
    for i in 0..6 {
        let xd = 3.0 + 5.0 * f64::from(i) + 1.5;
        r.push([xd, 1.3]);
        r.push([xd, -3.5]);
        r.push([xd, 1.3]);
    }
    r.extend_from_slice(&[
        [42.5, 1.3],
        [34.3, 1.3],
        [34.3, 15.9],
        [34.3, 12.2],
        [30.0, 12.2],
        [24.0, 9.0],
        [19.5, 5.0],
        [19.5, 1.3],
    ]);
    r
}
