//! A top view of a world: zones, walls (windows blue, closed doors in their colour, open doors
//! as gaps), objects, lamps (yellow), the route (green) and its start (a dark green disc).

use super::SimError;
use super::route::Route;
use super::world::{OpeningKind, World};
use image::{Rgb, RgbImage};

/// Pixels per metre of the preview.
pub const PX_PER_M: f64 = 12.0;
const MARGIN_PX: f64 = 10.0;

struct Canvas {
    img: RgbImage,
    x0: f64,
    y1: f64,
}

impl Canvas {
    fn px(&self, x: f64, y: f64) -> (f64, f64) {
        (
            (x - self.x0) * PX_PER_M + MARGIN_PX,
            (self.y1 - y) * PX_PER_M + MARGIN_PX,
        )
    }

    fn dot(&mut self, cx: f64, cy: f64, r: f64, c: [u8; 3]) {
        let (w, h) = self.img.dimensions();
        let ri = r.ceil() as i64;
        for dy in -ri..=ri {
            for dx in -ri..=ri {
                let (x, y) = (cx.round() as i64 + dx, cy.round() as i64 + dy);
                if ((dx * dx + dy * dy) as f64) <= r * r
                    && x >= 0
                    && y >= 0
                    && (x as u32) < w
                    && (y as u32) < h
                {
                    self.img.put_pixel(x as u32, y as u32, Rgb(c));
                }
            }
        }
    }

    fn line(&mut self, a: [f64; 2], b: [f64; 2], width: f64, c: [u8; 3]) {
        let (ax, ay) = self.px(a[0], a[1]);
        let (bx, by) = self.px(b[0], b[1]);
        let n = ((bx - ax).hypot(by - ay)).ceil().max(1.0) as usize;
        for i in 0..=n {
            let t = i as f64 / n as f64;
            self.dot(ax + t * (bx - ax), ay + t * (by - ay), width / 2.0, c);
        }
    }

    fn fill(&mut self, poly: &[[f64; 2]], c: [u8; 3]) {
        let pts: Vec<(f64, f64)> = poly.iter().map(|p| self.px(p[0], p[1])).collect();
        let (w, h) = self.img.dimensions();
        let minx = pts
            .iter()
            .map(|p| p.0)
            .fold(f64::INFINITY, f64::min)
            .max(0.0) as u32;
        let maxx = (pts.iter().map(|p| p.0).fold(0.0, f64::max) as u32).min(w - 1);
        let miny = pts
            .iter()
            .map(|p| p.1)
            .fold(f64::INFINITY, f64::min)
            .max(0.0) as u32;
        let maxy = (pts.iter().map(|p| p.1).fold(0.0, f64::max) as u32).min(h - 1);
        for y in miny..=maxy {
            for x in minx..=maxx {
                let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
                let mut inside = false;
                let mut j = pts.len() - 1;
                for i in 0..pts.len() {
                    let (xi, yi) = pts[i];
                    let (xj, yj) = pts[j];
                    if (yi > py) != (yj > py) && px < (xj - xi) * (py - yi) / (yj - yi) + xi {
                        inside = !inside;
                    }
                    j = i;
                }
                if inside {
                    self.img.put_pixel(x, y, Rgb(c));
                }
            }
        }
    }
}

/// Draws the top view of `world` with its route.
pub fn preview(world: &World) -> Result<RgbImage, SimError> {
    world.validate()?;
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for w in &world.walls {
        for p in [w.from, w.to] {
            lo = [lo[0].min(p[0]), lo[1].min(p[1])];
            hi = [hi[0].max(p[0]), hi[1].max(p[1])];
        }
    }
    for p in &world.route {
        lo = [lo[0].min(p[0]), lo[1].min(p[1])];
        hi = [hi[0].max(p[0]), hi[1].max(p[1])];
    }
    let wpx = ((hi[0] - lo[0]) * PX_PER_M + 2.0 * MARGIN_PX).ceil() as u32;
    let hpx = ((hi[1] - lo[1]) * PX_PER_M + 2.0 * MARGIN_PX).ceil() as u32;
    if wpx > 8000 || hpx > 8000 {
        return Err(SimError::World(
            "the world is too large for a preview".into(),
        ));
    }
    let mut c = Canvas {
        img: RgbImage::from_pixel(wpx, hpx, Rgb([255, 255, 255])),
        x0: lo[0],
        y1: hi[1],
    };
    for z in &world.zones {
        let col = world.materials.get(&z.floor).map_or([220; 3], |m| m.color);
        let light = col.map(|v| 255 - (255 - v) / 3);
        c.fill(
            &[z.min, [z.max[0], z.min[1]], z.max, [z.min[0], z.max[1]]],
            light,
        );
    }
    for w in &world.walls {
        c.line(w.from, w.to, 3.0, [40, 40, 40]);
        let len = w.length_m();
        let at = |s: f64| {
            [
                w.from[0] + (w.to[0] - w.from[0]) * s / len,
                w.from[1] + (w.to[1] - w.from[1]) * s / len,
            ]
        };
        for o in &w.openings {
            let col = match o.kind {
                OpeningKind::OpenDoor => [250, 250, 250],
                OpeningKind::Window => [90, 160, 240],
                OpeningKind::ClosedDoor => o
                    .material
                    .as_ref()
                    .and_then(|m| world.materials.get(m))
                    .map_or([120, 80, 40], |m| m.color),
            };
            c.line(at(o.start_m), at(o.end_m), 3.0, col);
        }
    }
    for o in &world.objects {
        let col = world
            .materials
            .get(&o.material)
            .map_or([200, 60, 60], |m| m.color);
        c.fill(&o.footprint().polygon, col);
    }
    let route = Route::plan(&world.route, 1)?;
    let n = (route.duration_s() * 4.0) as usize;
    let mut prev = route.pose_at(0.0);
    for i in 1..=n {
        let p = route.pose_at(route.duration_s() * i as f64 / n as f64);
        c.line([prev.x, prev.y], [p.x, p.y], 2.0, [30, 170, 60]);
        prev = p;
    }
    for l in &world.lamps {
        let (x, y) = c.px(l.x_m, l.y_m);
        c.dot(x, y, 2.0, [240, 200, 0]);
    }
    let start = route.pose_at(0.0);
    let (sx, sy) = c.px(start.x, start.y);
    c.dot(sx, sy, 4.0, [0, 100, 30]);
    let (hx, hy) = c.px(
        start.x + 0.8 * start.theta.cos(),
        start.y + 0.8 * start.theta.sin(),
    );
    c.dot(hx, hy, 2.0, [0, 100, 30]);
    Ok(c.img)
}
