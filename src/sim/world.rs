//! The world file: a one-floor plan of walls (with doors, windows and decals), zones, ceiling
//! lamps, objects and the robot's route. JSON via serde; docs/world-format.md describes it.

use super::SimError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A floor plan with everything the renderer and the scenarios need. Coordinates are metres in
/// the world frame (x east, y north, z up; the floor is z = 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct World {
    pub name: String,
    /// Height of the flat ceiling; walls without their own height reach it.
    pub ceiling_height_m: f64,
    /// Uniform light every surface receives, in the same units as lamp irradiance.
    pub ambient: f64,
    /// Tints of the ambient, the sun and the lamps (default: bluish sky, warm sun, warm-white lamps).
    #[serde(default)]
    pub light_colors: LightColors,
    /// Materials by name; walls, zones, decals and objects refer to them.
    pub materials: BTreeMap<String, Material>,
    /// Named areas (rooms, passages, corners); the first zone containing a point owns it.
    pub zones: Vec<Zone>,
    pub walls: Vec<Wall>,
    pub lamps: Vec<Lamp>,
    pub objects: Vec<Object>,
    /// Waypoints of the robot's route (x, y); the route drives them in order and back to the first.
    pub route: Vec<[f64; 2]>,
}

/// Relative RGB tints of the three kinds of light, against a daylight (6500 K) white balance.
/// The renderer scales each to mean 1, so a tint sets the hue and the intensity the brightness.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LightColors {
    /// Light from the sky and from inter-reflection that reaches every surface (~10 000 K).
    pub ambient: [f64; 3],
    /// Direct sunlight through the windows (~5500 K).
    pub sun: [f64; 3],
    /// The ceiling lamps (~5000 K, neutral to warm white).
    pub lamps: [f64; 3],
}

impl Default for LightColors {
    fn default() -> Self {
        Self {
            ambient: [0.90, 0.97, 1.13],
            sun: [1.07, 1.00, 0.93],
            lamps: [1.11, 0.99, 0.90],
        }
    }
}

impl LightColors {
    /// All three white: the lights of worlds before tints existed.
    pub const WHITE: LightColors = LightColors {
        ambient: [1.0; 3],
        sun: [1.0; 3],
        lamps: [1.0; 3],
    };

    /// The three tints each scaled to mean 1 (ambient, sun, lamps).
    pub fn normalised(&self) -> [[f64; 3]; 3] {
        [self.ambient, self.sun, self.lamps].map(|t| {
            let mean = (t[0] + t[1] + t[2]) / 3.0;
            t.map(|c| c / mean)
        })
    }
}

/// How a surface looks: colour, procedural pattern and gloss.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Diffuse albedo as 8-bit sRGB-ish values.
    pub color: [u8; 3],
    #[serde(default)]
    pub pattern: Pattern,
    /// Specular (Blinn-Phong) strength in [0, 1]; 0 is matte.
    #[serde(default)]
    pub specular: f64,
    /// Blinn-Phong exponent; larger is a tighter highlight.
    #[serde(default = "default_shininess")]
    pub shininess: f64,
}

fn default_shininess() -> f64 {
    40.0
}

/// Procedural surface patterns, evaluated in surface coordinates (metres).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Pattern {
    #[default]
    Plain,
    /// Paint or plaster: brightness varies smoothly by up to ±`amount`.
    Noise { amount: f64, scale_m: f64 },
    /// Square tiles with grout lines; each tile's brightness varies by up to ±`jitter`.
    Tiles {
        size_m: f64,
        grout: [u8; 3],
        jitter: f64,
    },
    /// Horizontal bands of `height_m` alternating with `color2` (e.g. a notice board).
    Stripes { height_m: f64, color2: [u8; 3] },
    /// Rows of dark blocks, like printed text on a sign or poster.
    Text { ink: [u8; 3], line_m: f64 },
}

/// A rectangular area with a floor material and a kind (used to place and count objects).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Zone {
    pub name: String,
    pub kind: ZoneKind,
    pub min: [f64; 2],
    pub max: [f64; 2],
    pub floor: String,
    #[serde(default = "default_ceiling")]
    pub ceiling: String,
}

fn default_ceiling() -> String {
    "ceiling".into()
}

/// What a zone is, as the thesis names the places of its test building.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ZoneKind {
    Classroom,
    Office,
    Hall,
    LongPassage,
    ShortPassage,
    Corner,
}

/// A vertical wall along a segment. "Left" is the side to the left when walking `from` → `to`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    pub from: [f64; 2],
    pub to: [f64; 2],
    /// Defaults to the ceiling height.
    #[serde(default)]
    pub height_m: Option<f64>,
    /// Material of the left side (and of the right side unless `right_material` is set).
    pub material: String,
    #[serde(default)]
    pub right_material: Option<String>,
    /// An outside wall: only its windows let the sun in (see `render::lighting`).
    #[serde(default)]
    pub exterior: bool,
    #[serde(default)]
    pub openings: Vec<Opening>,
    #[serde(default)]
    pub decals: Vec<Decal>,
}

/// A door or window: a rectangle of the wall from `start_m` to `end_m` along it and from
/// `bottom_m` to `top_m` above the floor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Opening {
    pub kind: OpeningKind,
    pub start_m: f64,
    pub end_m: f64,
    pub bottom_m: f64,
    pub top_m: f64,
    /// The door leaf's material (closed doors) or the glass tint (windows).
    #[serde(default)]
    pub material: Option<String>,
}

/// Open doors let everything through; closed doors are solid; windows stop the camera, the
/// lidar and lamp light but let the sun in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OpeningKind {
    OpenDoor,
    ClosedDoor,
    Window,
}

/// A poster, sign, notice board or blackboard painted on one side of a wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decal {
    pub start_m: f64,
    pub end_m: f64,
    pub bottom_m: f64,
    pub top_m: f64,
    pub material: String,
    pub side: Side,
}

/// Which side of a wall a decal is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Left,
    Right,
}

/// A ceiling lamp: a point light just below the ceiling that shines downwards.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Lamp {
    pub x_m: f64,
    pub y_m: f64,
    /// Irradiance on a floor facing it at 1 m (before the falloff), in ambient units.
    pub intensity: f64,
    /// Beyond this distance the lamp contributes nothing.
    pub range_m: f64,
}

/// A movable object with a stable id.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Object {
    pub id: u32,
    pub kind: ObjectKind,
    /// Name of the zone it stands in (for the scenario scripts).
    pub zone: String,
    pub x_m: f64,
    pub y_m: f64,
    #[serde(default)]
    pub yaw_rad: f64,
    /// Footprint: length × width for boxes and tables; `[diameter, diameter]` for round shapes.
    pub size_m: [f64; 2],
    pub height_m: f64,
    pub material: String,
}

/// Object shapes. Boxes and tables are rectangles, bins and columns are round.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectKind {
    Box,
    Table,
    Bin,
    Cylinder,
    /// A person-sized column.
    Column,
}

impl ObjectKind {
    /// Whether the footprint is a circle (diameter `size_m[0]`) rather than a rectangle.
    pub fn is_round(self) -> bool {
        matches!(self, Self::Bin | Self::Cylinder | Self::Column)
    }
}

/// Where an object stands on the floor: its centre and outline polygon (counter-clockwise).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Footprint {
    pub center: [f64; 2],
    pub polygon: Vec<[f64; 2]>,
}

impl Object {
    /// The outline on the floor (round shapes as 16-gons).
    pub fn footprint(&self) -> Footprint {
        let polygon = if self.kind.is_round() {
            let r = self.size_m[0] / 2.0;
            (0..16)
                .map(|i| {
                    let a = f64::from(i) * std::f64::consts::TAU / 16.0;
                    [self.x_m + r * a.cos(), self.y_m + r * a.sin()]
                })
                .collect()
        } else {
            let (s, c) = self.yaw_rad.sin_cos();
            let (hx, hy) = (self.size_m[0] / 2.0, self.size_m[1] / 2.0);
            [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
                .iter()
                .map(|&(px, py)| [self.x_m + c * px - s * py, self.y_m + s * px + c * py])
                .collect()
        };
        Footprint {
            center: [self.x_m, self.y_m],
            polygon,
        }
    }
}

impl Wall {
    /// Length of the wall in metres.
    pub fn length_m(&self) -> f64 {
        (self.to[0] - self.from[0]).hypot(self.to[1] - self.from[1])
    }
}

impl World {
    /// Parses a world from JSON and validates it.
    pub fn from_json(text: &str) -> Result<Self, SimError> {
        let world: World =
            serde_json::from_str(text).map_err(|e| SimError::World(format!("world file: {e}")))?;
        world.validate()?;
        Ok(world)
    }

    /// The world as pretty-printed JSON.
    pub fn to_json(&self) -> Result<String, SimError> {
        serde_json::to_string_pretty(self).map_err(|e| SimError::World(e.to_string()))
    }

    /// The zone containing a point, if any (first match wins).
    pub fn zone_at(&self, x: f64, y: f64) -> Option<&Zone> {
        self.zones
            .iter()
            .find(|z| x >= z.min[0] && x <= z.max[0] && y >= z.min[1] && y <= z.max[1])
    }

    /// Checks names, numbers and the route.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |what: String| Err(SimError::World(what));
        if !(self.ceiling_height_m.is_finite() && self.ceiling_height_m > 0.5) {
            return bad("ceiling_height_m must be above 0.5 m".into());
        }
        if !(self.ambient.is_finite() && self.ambient >= 0.0) {
            return bad("ambient must be a non-negative number".into());
        }
        let c = &self.light_colors;
        for (name, t) in [("ambient", c.ambient), ("sun", c.sun), ("lamps", c.lamps)] {
            if !(finite(&t) && t.iter().all(|&v| v >= 0.0) && t.iter().sum::<f64>() > 0.0) {
                return bad(format!(
                    "light_colors.{name}: needs three finite non-negative numbers, not all 0"
                ));
            }
        }
        let known = |name: &str, what: &str| -> Result<(), SimError> {
            if self.materials.contains_key(name) {
                Ok(())
            } else {
                Err(SimError::World(format!(
                    "{what}: unknown material {name:?}"
                )))
            }
        };
        for (i, z) in self.zones.iter().enumerate() {
            known(&z.floor, &format!("zones[{i}].floor"))?;
            known(&z.ceiling, &format!("zones[{i}].ceiling"))?;
        }
        for (i, w) in self.walls.iter().enumerate() {
            let what = format!("walls[{i}]");
            known(&w.material, &what)?;
            if let Some(m) = &w.right_material {
                known(m, &what)?;
            }
            if !finite(&[w.from[0], w.from[1], w.to[0], w.to[1]]) || w.length_m() < 1e-6 {
                return bad(format!("{what}: needs two distinct finite end points"));
            }
            for o in &w.openings {
                if let Some(m) = &o.material {
                    known(m, &what)?;
                }
                if !(o.start_m < o.end_m && o.bottom_m < o.top_m) {
                    return bad(format!(
                        "{what}: an opening needs start < end and bottom < top"
                    ));
                }
            }
            for d in &w.decals {
                known(&d.material, &what)?;
            }
        }
        for (i, o) in self.objects.iter().enumerate() {
            known(&o.material, &format!("objects[{i}]"))?;
            let ok = finite(&[o.x_m, o.y_m, o.yaw_rad, o.height_m])
                && o.size_m.iter().all(|s| s.is_finite() && *s > 0.0)
                && o.height_m > 0.0;
            if !ok {
                return bad(format!(
                    "objects[{i}]: needs a finite position and positive size"
                ));
            }
            if self.objects[..i].iter().any(|p| p.id == o.id) {
                return bad(format!("objects[{i}]: duplicate id {}", o.id));
            }
        }
        for (i, l) in self.lamps.iter().enumerate() {
            if !(finite(&[l.x_m, l.y_m, l.intensity, l.range_m]) && l.range_m > 0.0) {
                return bad(format!(
                    "lamps[{i}]: needs finite numbers and a positive range"
                ));
            }
        }
        if self.route.len() < 2 || !self.route.iter().all(|p| finite(p)) {
            return bad("route: needs at least two finite waypoints".into());
        }
        Ok(())
    }
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}
