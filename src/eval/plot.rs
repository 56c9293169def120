//! A top view (x, y) of the ground truth and the aligned estimate as SVG, the estimate coloured
//! by its error, with a colour bar. Hand-written SVG text, no drawing crate.

use super::AteResult;
use std::fmt::Write;

const SIZE: f64 = 800.0;
const MARGIN: f64 = 60.0;
const BAR_WIDTH: f64 = 18.0;

/// Colour stops of the error scale (blue, cyan, green, yellow, red), low to high.
const STOPS: [(f64, [u8; 3]); 5] = [
    (0.0, [48, 18, 200]),
    (0.25, [30, 160, 230]),
    (0.5, [60, 190, 90]),
    (0.75, [240, 200, 40]),
    (1.0, [215, 40, 30]),
];

/// The colour of `t` in [0, 1] on the error scale, as `#rrggbb`.
fn colour(t: f64) -> String {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let k = STOPS
        .iter()
        .rposition(|s| s.0 <= t)
        .unwrap_or(0)
        .min(STOPS.len() - 2);
    let (t0, c0) = STOPS[k];
    let (t1, c1) = STOPS[k + 1];
    let f = (t - t0) / (t1 - t0);
    let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    format!(
        "#{:02x}{:02x}{:02x}",
        mix(c0[0], c1[0]),
        mix(c0[1], c1[1]),
        mix(c0[2], c1[2])
    )
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The SVG document for an ATE result; `title` is printed on top, `unit` after the bar labels.
pub fn ate_svg(result: &AteResult, title: &str, unit: &str) -> String {
    let gt: Vec<(f64, f64)> = result
        .aligned
        .gt
        .iter()
        .map(|p| (p.pose.translation.x, p.pose.translation.y))
        .collect();
    let est: Vec<(f64, f64)> = result
        .aligned
        .est
        .iter()
        .map(|p| (p.pose.translation.x, p.pose.translation.y))
        .collect();
    let all = gt.iter().chain(&est);
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let span = (x1 - x0).max(y1 - y0).max(1e-9);
    let plot = SIZE - 2.0 * MARGIN;
    let scale = plot / span;
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let to_px = |(x, y): (f64, f64)| {
        (
            MARGIN + plot / 2.0 + (x - cx) * scale,
            MARGIN + plot / 2.0 - (y - cy) * scale,
        )
    };
    let (lo, hi) = (result.stats.min, result.stats.max);
    let norm = |e: f64| if hi > lo { (e - lo) / (hi - lo) } else { 0.0 };

    let width = SIZE + 120.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{SIZE}" viewBox="0 0 {width} {SIZE}" font-family="sans-serif" font-size="13">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{MARGIN}" y="30" font-size="16">{}</text>"#,
        escape(title)
    );
    let mut path = String::new();
    for (k, &p) in gt.iter().enumerate() {
        let (px, py) = to_px(p);
        let _ = write!(path, "{}{px:.2},{py:.2} ", if k == 0 { "M" } else { "L" });
    }
    let _ = writeln!(
        s,
        r##"<path d="{}" fill="none" stroke="#555" stroke-width="1.5" stroke-dasharray="5,3"/>"##,
        path.trim_end()
    );
    for k in 1..est.len() {
        let (ax, ay) = to_px(est[k - 1]);
        let (bx, by) = to_px(est[k]);
        let e = (result.errors[k - 1] + result.errors[k]) / 2.0;
        let _ = writeln!(
            s,
            r#"<line x1="{ax:.2}" y1="{ay:.2}" x2="{bx:.2}" y2="{by:.2}" stroke="{}" stroke-width="2.5" stroke-linecap="round"/>"#,
            colour(norm(e))
        );
    }
    if let Some(&first) = est.first() {
        let (px, py) = to_px(first);
        let _ = writeln!(
            s,
            r#"<circle cx="{px:.2}" cy="{py:.2}" r="5" fill="none" stroke="black"/><text x="{:.2}" y="{:.2}">start</text>"#,
            px + 8.0,
            py - 8.0
        );
    }
    // Colour bar, high at the top.
    let bar_x = SIZE + 10.0;
    let steps = 50;
    let step_h = plot / f64::from(steps);
    for i in 0..steps {
        let t = 1.0 - (f64::from(i) + 0.5) / f64::from(steps);
        let _ = writeln!(
            s,
            r#"<rect x="{bar_x}" y="{:.2}" width="{BAR_WIDTH}" height="{:.2}" fill="{}"/>"#,
            MARGIN + f64::from(i) * step_h,
            step_h + 0.5,
            colour(t)
        );
    }
    let label_x = bar_x + BAR_WIDTH + 4.0;
    let _ = writeln!(
        s,
        r#"<text x="{label_x}" y="{:.2}">{hi:.4} {}</text>"#,
        MARGIN + 10.0,
        escape(unit)
    );
    let _ = writeln!(
        s,
        r#"<text x="{label_x}" y="{:.2}">{lo:.4} {}</text>"#,
        MARGIN + plot,
        escape(unit)
    );
    // Scale bar and legend.
    let metres = nice_length(span / 5.0);
    let bar_px = metres * scale;
    let y = SIZE - 25.0;
    let _ = writeln!(
        s,
        r#"<line x1="{MARGIN}" y1="{y}" x2="{:.2}" y2="{y}" stroke="black" stroke-width="2"/><text x="{MARGIN}" y="{:.2}">{metres} m</text>"#,
        MARGIN + bar_px,
        y - 6.0
    );
    let _ = writeln!(
        s,
        r##"<text x="{:.2}" y="{y}">dashed grey: ground truth; coloured: aligned estimate (x right, y up)</text>"##,
        MARGIN + bar_px + 20.0
    );
    s.push_str("</svg>\n");
    s
}

/// 1, 2 or 5 times a power of ten, at most `x`.
fn nice_length(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&v| v <= x)
        .unwrap_or(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::{AteOptions, Trajectory, ate};
    use crate::geometry::Pose2;

    #[test]
    fn colours_run_from_blue_to_red() {
        assert_eq!(colour(0.0), "#3012c8");
        assert_eq!(colour(1.0), "#d7281e");
        assert_eq!(colour(f64::NAN), colour(0.0));
        assert_eq!(nice_length(0.37), 0.2);
        assert_eq!(nice_length(7.0), 5.0);
    }

    #[test]
    fn svg_has_both_trajectories_and_a_colour_bar() {
        let gt =
            Trajectory::from_planar((0..10).map(|k| (k as f64, Pose2::new(k as f64, 0.0, 0.0))));
        let est = Trajectory::from_planar(
            (0..10).map(|k| (k as f64, Pose2::new(k as f64, 0.01 * (k * k) as f64, 0.0))),
        );
        let r = ate(&gt, &est, &AteOptions::default()).unwrap();
        let svg = ate_svg(&r, "ATE <test>", "m");
        assert!(svg.starts_with("<svg"));
        assert!(svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<line").count(), 9 + 1);
        assert!(svg.contains("ATE &lt;test&gt;"));
        assert!(svg.contains("stroke-dasharray"));
        assert!(svg.contains(&format!("{:.4} m", r.stats.max)));
    }
}
