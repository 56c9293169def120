//! `OccupancyMap`: the map snapshot every consumer shares (the engine fills it, the service
//! serves it, nav plans on it), with ROS map_server PGM/YAML, PNG and JSON input/output.
//!
//! Cell values follow nav_msgs/OccupancyGrid: -1 unknown, 0..=100 occupancy percent, rows
//! stored from the bottom row (y = 0) up; `origin` is the world pose of the lower-left corner of
//! cell (0, 0).

use crate::geometry::Pose2;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The value of a cell never observed.
pub const UNKNOWN: i8 = -1;
/// The value of a cell known to be free.
pub const FREE: i8 = 0;
/// The value of a cell known to be occupied.
pub const OCCUPIED: i8 = 100;

/// The largest map accepted (cells), so a bad header cannot ask for an absurd allocation.
pub const MAX_CELLS: u64 = 1 << 28;

/// Cells at or above this percent are written as occupied (ROS map_saver's threshold_occupied).
pub const SAVE_OCCUPIED_PERCENT: i8 = 65;
/// Known cells at or below this percent are written as free (ROS map_saver's threshold_free).
pub const SAVE_FREE_PERCENT: i8 = 25;

/// PGM grey levels written for free / occupied / unknown cells (as ROS map_saver).
const PGM_FREE: u8 = 254;
const PGM_OCCUPIED: u8 = 0;
const PGM_UNKNOWN: u8 = 205;

/// Why a map could not be built, read or written.
#[derive(Debug, Error)]
pub enum MapError {
    #[error(
        "map: width and height must be at least 1 and at most {MAX_CELLS} cells in total, got {width}x{height}"
    )]
    Dimensions { width: u64, height: u64 },
    #[error("map: resolution_m must be finite and > 0, got {0}")]
    Resolution(f64),
    #[error("map: origin must be finite, got {0:?}")]
    Origin(Pose2),
    #[error("map: expected {expected} cells (width x height), got {got}")]
    CellCount { expected: usize, got: usize },
    #[error("map: cell {index} has value {value}, expected -1 or 0..=100")]
    CellValue { index: usize, value: i8 },
    #[error("map: cell ({x}, {y}) is outside the {width}x{height} grid")]
    OutOfBounds {
        x: i64,
        y: i64,
        width: u32,
        height: u32,
    },
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("pgm: {0}")]
    Pgm(String),
    #[error("{path}: line {line}: {message}")]
    Yaml {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error("{path}: missing key `{key}`")]
    MissingKey { path: PathBuf, key: &'static str },
    #[error("{path}: {message}")]
    YamlValue { path: PathBuf, message: String },
    #[error("png: {0}")]
    Png(#[from] image::ImageError),
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
}

/// How a map image's grey levels become cell values (ROS map_server `mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageMode {
    /// Occupied, free or unknown only.
    Trinary,
    /// Between the thresholds, a linear occupancy percent.
    Scale,
    /// The pixel value is the cell value (values above 100 are unknown).
    Raw,
}

impl ImageMode {
    fn as_str(self) -> &'static str {
        match self {
            ImageMode::Trinary => "trinary",
            ImageMode::Scale => "scale",
            ImageMode::Raw => "raw",
        }
    }
}

/// How map_server interprets image grey levels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageInterpretation {
    pub negate: bool,
    pub occupied_thresh: f64,
    pub free_thresh: f64,
    pub mode: ImageMode,
}

impl Default for ImageInterpretation {
    fn default() -> Self {
        Self {
            negate: false,
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            mode: ImageMode::Trinary,
        }
    }
}

impl ImageInterpretation {
    /// The cell value map_server gives a pixel of grey level `p` (0..=255).
    pub fn cell_value(&self, p: u8) -> i8 {
        if self.mode == ImageMode::Raw {
            return if p <= 100 { p as i8 } else { UNKNOWN };
        }
        let p = if self.negate { 255 - p } else { p };
        let occ = (255.0 - f64::from(p)) / 255.0;
        if occ > self.occupied_thresh {
            OCCUPIED
        } else if occ < self.free_thresh {
            FREE
        } else if self.mode == ImageMode::Scale {
            let ratio = (occ - self.free_thresh) / (self.occupied_thresh - self.free_thresh);
            (99.0 * ratio).round().clamp(0.0, 99.0) as i8
        } else {
            UNKNOWN
        }
    }

    fn validate(&self, path: &Path) -> Result<(), MapError> {
        let ok = (0.0..=1.0).contains(&self.free_thresh)
            && (0.0..=1.0).contains(&self.occupied_thresh)
            && self.free_thresh <= self.occupied_thresh;
        if ok {
            Ok(())
        } else {
            Err(MapError::YamlValue {
                path: path.to_path_buf(),
                message: format!(
                    "need 0 <= free_thresh ({}) <= occupied_thresh ({}) <= 1",
                    self.free_thresh, self.occupied_thresh
                ),
            })
        }
    }
}

/// A 2-D occupancy grid snapshot. Build it with [`OccupancyMap::new`] (or deserialize it), which
/// validates every field, so a map in hand is always consistent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawMap")]
pub struct OccupancyMap {
    pub width: u32,
    pub height: u32,
    pub resolution_m: f64,
    pub origin: Pose2,
    pub cells: Vec<i8>,
}

/// The unvalidated shape of a map, as it arrives in JSON.
#[derive(Deserialize)]
struct RawMap {
    width: u32,
    height: u32,
    resolution_m: f64,
    origin: Pose2,
    cells: Vec<i8>,
}

impl TryFrom<RawMap> for OccupancyMap {
    type Error = MapError;
    fn try_from(raw: RawMap) -> Result<Self, MapError> {
        OccupancyMap::new(
            raw.width,
            raw.height,
            raw.resolution_m,
            raw.origin,
            raw.cells,
        )
    }
}

fn check_dimensions(width: u64, height: u64) -> Result<(), MapError> {
    if width == 0 || height == 0 || width * height > MAX_CELLS {
        return Err(MapError::Dimensions { width, height });
    }
    Ok(())
}

impl OccupancyMap {
    /// A validated map: positive dimensions, finite positive resolution, finite origin,
    /// `width * height` cells each -1 or 0..=100.
    pub fn new(
        width: u32,
        height: u32,
        resolution_m: f64,
        origin: Pose2,
        cells: Vec<i8>,
    ) -> Result<Self, MapError> {
        check_dimensions(u64::from(width), u64::from(height))?;
        if !(resolution_m.is_finite() && resolution_m > 0.0) {
            return Err(MapError::Resolution(resolution_m));
        }
        if !origin.is_finite() {
            return Err(MapError::Origin(origin));
        }
        let expected = width as usize * height as usize;
        if cells.len() != expected {
            return Err(MapError::CellCount {
                expected,
                got: cells.len(),
            });
        }
        if let Some((index, &value)) = cells
            .iter()
            .enumerate()
            .find(|(_, v)| !(**v == UNKNOWN || (0..=100).contains(*v)))
        {
            return Err(MapError::CellValue { index, value });
        }
        Ok(Self {
            width,
            height,
            resolution_m,
            origin,
            cells,
        })
    }

    /// A map with every cell set to `value`.
    pub fn filled(
        width: u32,
        height: u32,
        resolution_m: f64,
        origin: Pose2,
        value: i8,
    ) -> Result<Self, MapError> {
        check_dimensions(u64::from(width), u64::from(height))?;
        let cells = vec![value; width as usize * height as usize];
        Self::new(width, height, resolution_m, origin, cells)
    }

    /// The number of cells.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// Always false: a valid map has at least one cell.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// Whether cell (x, y) is inside the grid.
    pub fn contains(&self, x: i64, y: i64) -> bool {
        x >= 0 && y >= 0 && x < i64::from(self.width) && y < i64::from(self.height)
    }

    /// The row-major index of cell (x, y), if it is inside the grid.
    pub fn index(&self, x: i64, y: i64) -> Option<usize> {
        self.contains(x, y)
            .then(|| y as usize * self.width as usize + x as usize)
    }

    /// The cell (x, y) of a row-major index.
    pub fn cell_of_index(&self, index: usize) -> (u32, u32) {
        let w = self.width as usize;
        ((index % w) as u32, (index / w) as u32)
    }

    /// The value of cell (x, y), if it is inside the grid.
    pub fn get(&self, x: i64, y: i64) -> Option<i8> {
        self.index(x, y).map(|i| self.cells[i])
    }

    /// Sets cell (x, y); refuses values other than -1 or 0..=100 and cells outside the grid.
    pub fn set(&mut self, x: i64, y: i64, value: i8) -> Result<(), MapError> {
        let index = self.index(x, y).ok_or(MapError::OutOfBounds {
            x,
            y,
            width: self.width,
            height: self.height,
        })?;
        if !(value == UNKNOWN || (0..=100).contains(&value)) {
            return Err(MapError::CellValue { index, value });
        }
        self.cells[index] = value;
        Ok(())
    }

    /// The (possibly out-of-grid) cell containing world point (x, y).
    pub fn world_to_cell_unbounded(&self, x: f64, y: f64) -> (i64, i64) {
        let (lx, ly) = self.origin.inverse().transform_point(x, y);
        (
            (lx / self.resolution_m).floor() as i64,
            (ly / self.resolution_m).floor() as i64,
        )
    }

    /// The cell containing world point (x, y), if it is inside the grid.
    pub fn world_to_cell(&self, x: f64, y: f64) -> Option<(u32, u32)> {
        let (cx, cy) = self.world_to_cell_unbounded(x, y);
        self.contains(cx, cy).then_some((cx as u32, cy as u32))
    }

    /// The world position of the centre of cell (x, y).
    pub fn cell_center(&self, x: i64, y: i64) -> (f64, f64) {
        self.origin.transform_point(
            (x as f64 + 0.5) * self.resolution_m,
            (y as f64 + 0.5) * self.resolution_m,
        )
    }

    /// The grey level ROS map_saver writes for a cell value.
    fn pgm_level(value: i8) -> u8 {
        if value >= SAVE_OCCUPIED_PERCENT {
            PGM_OCCUPIED
        } else if (0..=SAVE_FREE_PERCENT).contains(&value) {
            PGM_FREE
        } else {
            PGM_UNKNOWN
        }
    }

    /// Grey levels top row first, the way images store them, from a per-cell function.
    fn image_rows(&self, level: impl Fn(i8) -> u8) -> Vec<u8> {
        let w = self.width as usize;
        let mut out = Vec::with_capacity(self.cells.len());
        for row in self.cells.chunks_exact(w).rev() {
            out.extend(row.iter().map(|&v| level(v)));
        }
        out
    }

    /// The map as a binary (P5) trinary PGM, as ROS map_saver writes it.
    pub fn to_pgm(&self) -> Vec<u8> {
        let mut out = format!(
            "P5\n# CREATOR: dikslam {:.3} m/pix\n{} {}\n255\n",
            self.resolution_m, self.width, self.height
        )
        .into_bytes();
        out.extend(self.image_rows(Self::pgm_level));
        out
    }

    /// A map from image grey levels stored top row first.
    fn from_image_rows(
        width: u32,
        height: u32,
        pixels: &[u8],
        resolution_m: f64,
        origin: Pose2,
        interp: &ImageInterpretation,
    ) -> Result<Self, MapError> {
        let w = width as usize;
        let mut cells = Vec::with_capacity(pixels.len());
        for row in pixels.chunks_exact(w).rev() {
            cells.extend(row.iter().map(|&p| interp.cell_value(p)));
        }
        Self::new(width, height, resolution_m, origin, cells)
    }

    /// Reads a binary (P5, maxval ≤ 255) PGM as map_server does.
    pub fn from_pgm(
        bytes: &[u8],
        resolution_m: f64,
        origin: Pose2,
        interp: &ImageInterpretation,
    ) -> Result<Self, MapError> {
        let (width, height, pixels) = parse_pgm(bytes)?;
        Self::from_image_rows(width, height, &pixels, resolution_m, origin, interp)
    }

    /// Writes `<stem>.yaml` at `yaml_path` and the PGM beside it (named `<stem>.pgm`), as
    /// ROS map_saver does; returns the PGM's path.
    pub fn write_ros_yaml(&self, yaml_path: &Path) -> Result<PathBuf, MapError> {
        let pgm_path = yaml_path.with_extension("pgm");
        let image_name = pgm_path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "map.pgm".to_string());
        write_file(&pgm_path, &self.to_pgm())?;
        write_file(yaml_path, self.ros_yaml(&image_name).as_bytes())?;
        Ok(pgm_path)
    }

    /// The map_server YAML describing this map with its image named `image_name`.
    pub fn ros_yaml(&self, image_name: &str) -> String {
        let interp = ImageInterpretation::default();
        let mut s = String::new();
        let _ = writeln!(s, "image: {image_name}");
        let _ = writeln!(s, "mode: {}", interp.mode.as_str());
        let _ = writeln!(s, "resolution: {}", self.resolution_m);
        let _ = writeln!(
            s,
            "origin: [{}, {}, {}]",
            self.origin.x, self.origin.y, self.origin.theta
        );
        let _ = writeln!(s, "negate: 0");
        let _ = writeln!(s, "occupied_thresh: {}", interp.occupied_thresh);
        let _ = writeln!(s, "free_thresh: {}", interp.free_thresh);
        s
    }

    /// Reads a map_server YAML and the image it names (PGM, or PNG), relative to the YAML's folder.
    pub fn read_ros_yaml(yaml_path: &Path) -> Result<Self, MapError> {
        let text = std::fs::read_to_string(yaml_path).map_err(|source| MapError::Io {
            path: yaml_path.to_path_buf(),
            source,
        })?;
        let meta = parse_ros_yaml(yaml_path, &text)?;
        let image_path = yaml_path
            .parent()
            .unwrap_or_else(|| Path::new("."))
            .join(&meta.image);
        let bytes = std::fs::read(&image_path).map_err(|source| MapError::Io {
            path: image_path.clone(),
            source,
        })?;
        if bytes.starts_with(b"P5") {
            Self::from_pgm(&bytes, meta.resolution_m, meta.origin, &meta.interp)
        } else {
            let grey = image::load_from_memory(&bytes)?.into_luma8();
            Self::from_image_rows(
                grey.width(),
                grey.height(),
                grey.as_raw(),
                meta.resolution_m,
                meta.origin,
                &meta.interp,
            )
        }
    }

    /// Grey levels for display: free white, occupied black, unknown mid-grey, others shaded.
    pub fn display_level(value: i8) -> u8 {
        if value < 0 {
            128
        } else {
            (255.0 - f64::from(value) * 2.55).round() as u8
        }
    }

    /// The map as an 8-bit grey image, top row first (free white, occupied black, unknown grey).
    pub fn to_grey_image(&self) -> image::GrayImage {
        let pixels = self.image_rows(Self::display_level);
        image::GrayImage::from_raw(self.width, self.height, pixels)
            .unwrap_or_else(|| image::GrayImage::new(self.width, self.height))
    }

    /// The map as an 8-bit grey PNG.
    pub fn to_png(&self) -> Result<Vec<u8>, MapError> {
        let mut out = std::io::Cursor::new(Vec::new());
        self.to_grey_image()
            .write_to(&mut out, image::ImageFormat::Png)?;
        Ok(out.into_inner())
    }

    /// The map as JSON (the fields of this struct).
    pub fn to_json(&self) -> Result<String, MapError> {
        Ok(serde_json::to_string(self)?)
    }

    /// A map from JSON, validated like [`OccupancyMap::new`].
    pub fn from_json(text: &str) -> Result<Self, MapError> {
        Ok(serde_json::from_str(text)?)
    }
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), MapError> {
    std::fs::write(path, bytes).map_err(|source| MapError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Parses a P5 PGM into (width, height, pixels top row first).
fn parse_pgm(bytes: &[u8]) -> Result<(u32, u32, Vec<u8>), MapError> {
    if !bytes.starts_with(b"P5") {
        return Err(MapError::Pgm(
            "not a binary PGM (magic number P5 expected)".into(),
        ));
    }
    let mut pos = 2;
    let mut fields = [0u64; 3];
    for (k, field) in fields.iter_mut().enumerate() {
        // Skip whitespace and comments, then read one decimal number.
        loop {
            match bytes.get(pos) {
                Some(b) if b.is_ascii_whitespace() => pos += 1,
                Some(b'#') => {
                    while bytes.get(pos).is_some_and(|&b| b != b'\n') {
                        pos += 1;
                    }
                }
                _ => break,
            }
        }
        let start = pos;
        while bytes.get(pos).is_some_and(u8::is_ascii_digit) {
            pos += 1;
        }
        let name = ["width", "height", "maxval"][k];
        let digits = std::str::from_utf8(&bytes[start..pos]).unwrap_or("");
        *field = digits
            .parse::<u64>()
            .map_err(|_| MapError::Pgm(format!("bad or missing {name} in header")))?;
    }
    let [width, height, maxval] = fields;
    if !(1..=255).contains(&maxval) {
        return Err(MapError::Pgm(format!(
            "maxval {maxval} unsupported (1..=255 only)"
        )));
    }
    if width > u64::from(u32::MAX) || height > u64::from(u32::MAX) {
        return Err(MapError::Dimensions { width, height });
    }
    check_dimensions(width, height)?;
    if !bytes.get(pos).is_some_and(u8::is_ascii_whitespace) {
        return Err(MapError::Pgm(
            "header must end with one whitespace byte".into(),
        ));
    }
    pos += 1;
    let n = (width * height) as usize;
    let data = &bytes[pos..];
    if data.len() < n {
        return Err(MapError::Pgm(format!(
            "{} pixel bytes, expected {n}",
            data.len()
        )));
    }
    let pixels = if maxval == 255 {
        data[..n].to_vec()
    } else {
        data[..n]
            .iter()
            .map(|&p| ((u64::from(p.min(maxval as u8)) * 255 + maxval / 2) / maxval) as u8)
            .collect()
    };
    Ok((width as u32, height as u32, pixels))
}

/// The fields of a map_server YAML this crate understands.
struct RosYaml {
    image: String,
    resolution_m: f64,
    origin: Pose2,
    interp: ImageInterpretation,
}

/// Parses the flat `key: value` subset of YAML map_server files use.
fn parse_ros_yaml(path: &Path, text: &str) -> Result<RosYaml, MapError> {
    let yaml_err = |line: usize, message: String| MapError::Yaml {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut image = None;
    let mut resolution = None;
    let mut origin = None;
    let mut interp = ImageInterpretation::default();
    for (i, raw_line) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = strip_comment(raw_line).trim();
        if line.is_empty() || line == "---" {
            continue;
        }
        let (key, value) = line
            .split_once(':')
            .ok_or_else(|| yaml_err(line_no, format!("expected `key: value`, got `{line}`")))?;
        let value = unquote(value.trim());
        let number = |v: &str| {
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    yaml_err(line_no, format!("`{}` is not a number: `{v}`", key.trim()))
                })
        };
        match key.trim() {
            "image" => image = Some(value.to_string()),
            "resolution" => resolution = Some(number(value)?),
            "origin" => {
                let inner = value
                    .strip_prefix('[')
                    .and_then(|v| v.strip_suffix(']'))
                    .ok_or_else(|| yaml_err(line_no, "origin must be [x, y, yaw]".into()))?;
                let parts = inner
                    .split(',')
                    .map(|p| number(p.trim()))
                    .collect::<Result<Vec<_>, _>>()?;
                if parts.len() != 3 {
                    return Err(yaml_err(line_no, "origin must be [x, y, yaw]".into()));
                }
                origin = Some(Pose2 {
                    x: parts[0],
                    y: parts[1],
                    theta: parts[2],
                });
            }
            "negate" => {
                interp.negate = match value {
                    "0" | "false" => false,
                    "1" | "true" => true,
                    _ => {
                        return Err(yaml_err(
                            line_no,
                            format!("negate must be 0 or 1, got `{value}`"),
                        ));
                    }
                }
            }
            "occupied_thresh" => interp.occupied_thresh = number(value)?,
            "free_thresh" => interp.free_thresh = number(value)?,
            "mode" => {
                interp.mode = match value {
                    "trinary" => ImageMode::Trinary,
                    "scale" => ImageMode::Scale,
                    "raw" => ImageMode::Raw,
                    _ => return Err(yaml_err(line_no, format!("unknown mode `{value}`"))),
                }
            }
            _ => {}
        }
    }
    let missing = |key| MapError::MissingKey {
        path: path.to_path_buf(),
        key,
    };
    let image = image
        .filter(|s| !s.is_empty())
        .ok_or_else(|| missing("image"))?;
    let resolution_m = resolution.ok_or_else(|| missing("resolution"))?;
    let origin = origin.ok_or_else(|| missing("origin"))?;
    interp.validate(path)?;
    Ok(RosYaml {
        image,
        resolution_m,
        origin,
        interp,
    })
}

/// The part of a YAML line before a `#` comment (outside quotes).
fn strip_comment(line: &str) -> &str {
    let mut quote = None;
    for (i, c) in line.char_indices() {
        match (c, quote) {
            ('"' | '\'', None) => quote = Some(c),
            (q, Some(open)) if q == open => quote = None,
            ('#', None) => return &line[..i],
            _ => {}
        }
    }
    line
}

fn unquote(value: &str) -> &str {
    for q in ['"', '\''] {
        if let Some(inner) = value.strip_prefix(q).and_then(|v| v.strip_suffix(q)) {
            return inner;
        }
    }
    value
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> OccupancyMap {
        // 4 wide, 3 high; bottom row first.
        let cells = vec![
            0, 0, 100, -1, //
            0, 100, 100, 0, //
            -1, -1, 0, 0,
        ];
        OccupancyMap::new(4, 3, 0.05, Pose2::new(-1.0, 2.0, 0.0), cells).unwrap()
    }

    #[test]
    fn new_refuses_inconsistent_maps() {
        let o = Pose2::identity();
        assert!(matches!(
            OccupancyMap::new(0, 3, 0.05, o, vec![]),
            Err(MapError::Dimensions { .. })
        ));
        assert!(matches!(
            OccupancyMap::new(2, 2, 0.0, o, vec![0; 4]),
            Err(MapError::Resolution(_))
        ));
        assert!(matches!(
            OccupancyMap::new(2, 2, 0.05, o, vec![0; 3]),
            Err(MapError::CellCount {
                expected: 4,
                got: 3
            })
        ));
        assert!(matches!(
            OccupancyMap::new(2, 2, 0.05, o, vec![0, 101, 0, 0]),
            Err(MapError::CellValue {
                index: 1,
                value: 101
            })
        ));
        let nan = Pose2 {
            x: f64::NAN,
            y: 0.0,
            theta: 0.0,
        };
        assert!(matches!(
            OccupancyMap::new(2, 2, 0.05, nan, vec![0; 4]),
            Err(MapError::Origin(_))
        ));
    }

    #[test]
    fn world_and_cell_conversions_agree() {
        let m = OccupancyMap::filled(10, 8, 0.5, Pose2::new(1.0, -2.0, 0.3), FREE).unwrap();
        for (x, y) in [(0, 0), (9, 7), (3, 5)] {
            let (wx, wy) = m.cell_center(x, y);
            assert_eq!(m.world_to_cell(wx, wy), Some((x as u32, y as u32)));
        }
        // The origin is the lower-left corner of cell (0, 0).
        let (wx, wy) = m.origin.transform_point(0.01, 0.01);
        assert_eq!(m.world_to_cell(wx, wy), Some((0, 0)));
        let (wx, wy) = m.origin.transform_point(-0.01, 0.01);
        assert_eq!(m.world_to_cell(wx, wy), None);
        assert_eq!(m.world_to_cell_unbounded(wx, wy), (-1, 0));
    }

    #[test]
    fn set_refuses_bad_values_and_cells() {
        let mut m = sample();
        assert!(m.set(4, 0, 0).is_err());
        assert!(m.set(0, 0, -5).is_err());
        m.set(3, 2, 100).unwrap();
        assert_eq!(m.get(3, 2), Some(100));
    }

    #[test]
    fn pgm_stores_top_row_first_with_map_saver_levels() {
        let pgm = sample().to_pgm();
        let (w, h, px) = parse_pgm(&pgm).unwrap();
        assert_eq!((w, h), (4, 3));
        // Top row of the map (y = 2) is first: unknown, unknown, free, free.
        assert_eq!(&px[..4], &[205, 205, 254, 254]);
        assert_eq!(&px[8..], &[254, 254, 0, 205]);
    }

    #[test]
    fn ros_yaml_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let yaml = dir.path().join("building.yaml");
        let m = sample();
        let pgm = m.write_ros_yaml(&yaml).unwrap();
        assert_eq!(pgm, dir.path().join("building.pgm"));
        let back = OccupancyMap::read_ros_yaml(&yaml).unwrap();
        assert_eq!(back, m);
    }

    #[test]
    fn map_saver_thresholds_make_trinary_values() {
        let cells = vec![-1, 0, 25, 26, 64, 65, 100, 50];
        let m = OccupancyMap::new(8, 1, 0.1, Pose2::identity(), cells).unwrap();
        let back = OccupancyMap::from_pgm(
            &m.to_pgm(),
            0.1,
            Pose2::identity(),
            &ImageInterpretation::default(),
        )
        .unwrap();
        assert_eq!(back.cells, vec![-1, 0, 0, -1, -1, 100, 100, -1]);
    }

    #[test]
    fn yaml_reader_handles_comments_quotes_negate_and_scale() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("m.pgm"), b"P5\n# c\n3 1\n255\n\x00\x80\xff").unwrap();
        let yaml = dir.path().join("m.yaml");
        std::fs::write(
            &yaml,
            "# a map\nimage: \"m.pgm\"  # the image\nresolution: 0.1\norigin: [1.5, -2, 0.0]\nnegate: 1\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: scale\n",
        )
        .unwrap();
        let m = OccupancyMap::read_ros_yaml(&yaml).unwrap();
        assert_eq!(m.origin, Pose2::new(1.5, -2.0, 0.0));
        // Negated: black is free, white occupied; 0x80 is in between: occ = 0.502 → scaled.
        assert_eq!(m.cells[0], 0);
        assert_eq!(m.cells[2], 100);
        let expected = (99.0_f64 * ((128.0 / 255.0 - 0.196) / (0.65 - 0.196))).round() as i8;
        assert_eq!(m.cells[1], expected);
    }

    #[test]
    fn bad_pgm_headers_are_refused() {
        let interp = ImageInterpretation::default();
        let o = Pose2::identity();
        for bad in [
            &b"P2\n2 2\n255\n0 0 0 0"[..],
            b"P5\n2\n",
            b"P5\n2 2\n65536\n\0\0\0\0\0\0\0\0",
            b"P5\n2 2\n255\n\0\0\0",
            b"P5\n0 2\n255\n",
            b"P5\n99999999 99999999\n255\n\0",
            b"P5 2 2 255",
            b"",
        ] {
            assert!(
                OccupancyMap::from_pgm(bad, 0.05, o, &interp).is_err(),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn bad_yaml_files_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("m.pgm"), sample().to_pgm()).unwrap();
        let cases = [
            "image: m.pgm\norigin: [0, 0, 0]\n",
            "image: m.pgm\nresolution: abc\norigin: [0, 0, 0]\n",
            "image: m.pgm\nresolution: 0.05\norigin: [0, 0]\n",
            "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nmode: magic\n",
            "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nfree_thresh: 0.9\n",
            "image: missing.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n",
            "image: m.pgm\nresolution: -1\norigin: [0, 0, 0]\n",
            "just text\n",
        ];
        for (i, text) in cases.iter().enumerate() {
            let yaml = dir.path().join(format!("bad{i}.yaml"));
            std::fs::write(&yaml, text).unwrap();
            assert!(OccupancyMap::read_ros_yaml(&yaml).is_err(), "{text}");
        }
        assert!(matches!(
            OccupancyMap::read_ros_yaml(&dir.path().join("none.yaml")),
            Err(MapError::Io { .. })
        ));
    }

    #[test]
    fn png_decodes_to_the_display_levels() {
        let m = sample();
        let png = m.to_png().unwrap();
        let img = image::load_from_memory(&png).unwrap();
        assert_eq!(img.color(), image::ColorType::L8);
        let grey = img.into_luma8();
        assert_eq!(grey.dimensions(), (4, 3));
        // Image row 0 is the map's top row (y = 2); map cell (2, 0) is occupied.
        assert_eq!(grey.get_pixel(0, 0).0[0], 128);
        assert_eq!(grey.get_pixel(2, 0).0[0], 255);
        assert_eq!(grey.get_pixel(2, 2).0[0], 0);
    }

    #[test]
    fn png_named_by_yaml_is_read() {
        let dir = tempfile::tempdir().unwrap();
        let m = sample();
        std::fs::write(dir.path().join("m.png"), m.to_png().unwrap()).unwrap();
        let yaml = dir.path().join("m.yaml");
        std::fs::write(&yaml, m.ros_yaml("m.png")).unwrap();
        let back = OccupancyMap::read_ros_yaml(&yaml).unwrap();
        // Display grey 128 reads as unknown, white free, black occupied.
        assert_eq!(back.cells, m.cells);
    }

    #[test]
    fn json_round_trip_validates() {
        let m = sample();
        let back = OccupancyMap::from_json(&m.to_json().unwrap()).unwrap();
        assert_eq!(back, m);
        let bad = r#"{"width":2,"height":2,"resolution_m":0.05,"origin":{"x":0,"y":0,"theta":0},"cells":[0,0,0]}"#;
        assert!(OccupancyMap::from_json(bad).is_err());
    }
}
