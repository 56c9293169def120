//! A picture of a plan: the map in grey, blocked (inflated) cells tinted, the path in red,
//! the start green and the goal blue.

use super::{CellClass, Costmap, Plan};
use crate::slam::{MapError, OccupancyMap};
use image::{Rgb, RgbImage};

/// The map with the plan drawn on it, top row first like the map's PNG.
pub fn plan_image(map: &OccupancyMap, costmap: &Costmap, plan: &Plan) -> RgbImage {
    let grey = map.to_grey_image();
    let (w, h) = grey.dimensions();
    let mut img = RgbImage::new(w, h);
    for (x, y, p) in grey.enumerate_pixels() {
        let v = p.0[0];
        let map_y = h - 1 - y;
        let inflated = v > 128
            && costmap
                .checked_cell(i64::from(x), i64::from(map_y))
                .is_some_and(|c| costmap.class(c) == CellClass::Blocked);
        let colour = if inflated {
            Rgb([255, 214, 170])
        } else {
            Rgb([v, v, v])
        };
        img.put_pixel(x, y, colour);
    }
    let mut put = |c: super::Cell, colour: Rgb<u8>| {
        if c.x < w && c.y < h {
            img.put_pixel(c.x, h - 1 - c.y, colour);
        }
    };
    for &c in &plan.cells {
        put(c, Rgb([220, 0, 0]));
    }
    if let (Some(&s), Some(&g)) = (plan.cells.first(), plan.cells.last()) {
        put(s, Rgb([0, 170, 0]));
        put(g, Rgb([0, 0, 230]));
    }
    img
}

/// [`plan_image`] as PNG bytes.
pub fn plan_png(map: &OccupancyMap, costmap: &Costmap, plan: &Plan) -> Result<Vec<u8>, MapError> {
    let mut out = std::io::Cursor::new(Vec::new());
    plan_image(map, costmap, plan).write_to(&mut out, image::ImageFormat::Png)?;
    Ok(out.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Pose2;
    use crate::nav::{CostParams, LivePlanner};
    use crate::slam::FREE;

    #[test]
    fn the_path_is_drawn_in_red_with_its_ends_marked() {
        let map = OccupancyMap::filled(20, 10, 0.1, Pose2::identity(), FREE).unwrap();
        let mut lp =
            LivePlanner::new(&map, CostParams::default(), (0.55, 0.55), (1.55, 0.55)).unwrap();
        let plan = lp.plan().unwrap();
        let png = plan_png(&map, lp.costmap(), &plan).unwrap();
        let img = image::load_from_memory(&png).unwrap().into_rgb8();
        // Map row 5 is image row 10 - 1 - 5 = 4.
        assert_eq!(img.get_pixel(5, 4).0, [0, 170, 0]);
        assert_eq!(img.get_pixel(10, 4).0, [220, 0, 0]);
        assert_eq!(img.get_pixel(15, 4).0, [0, 0, 230]);
        assert_eq!(img.get_pixel(10, 8).0, [255, 255, 255]);
    }
}
