//! Reuse of shadow-ray crossings between shading points that share a 2-D position (the
//! pixels of one wall or object column under a level camera): only their heights differ, so
//! each lamp's 2-D crossings, and the sun ray's walk over the grid, are found once and every
//! point only redoes the height tests.

use super::scene::{Hit2, Prim};

/// Where a shadow ray's 2-D path crosses one candidate occluder, in candidate order.
#[derive(Debug, Clone, Copy)]
pub struct Span {
    pub prim: Prim,
    pub r_in: f64,
    pub r_out: f64,
    /// Wall coordinate at entry (walls only).
    pub s: f64,
}

impl Span {
    /// The span of a 2-D crossing.
    pub fn of(h: &Hit2) -> Self {
        Self {
            prim: h.prim,
            r_in: h.r_in,
            r_out: h.r_out,
            s: h.s,
        }
    }
}

/// The crossings from one 2-D point to one lamp.
#[derive(Debug, Clone, Default)]
pub struct Crossings {
    frame: u64,
    key: [u64; 2],
    /// Horizontal distance to the lamp.
    pub rh: f64,
    pub spans: Vec<Span>,
}

/// One slot per lamp, valid for the frame it was filled in.
#[derive(Debug, Clone, Default)]
pub struct LampMemo {
    frame: u64,
    slots: Vec<Crossings>,
}

impl LampMemo {
    /// Forgets every slot (a new frame may use another scene).
    pub fn begin_frame(&mut self) {
        self.frame += 1;
    }

    /// The crossings stored this frame for lamp `li` from exactly (x, y).
    pub fn get(&self, li: usize, x: f64, y: f64) -> Option<&Crossings> {
        let c = self.slots.get(li)?;
        (self.frame != 0 && c.frame == self.frame && c.key == [x.to_bits(), y.to_bits()])
            .then_some(c)
    }

    /// Empties lamp `li`'s slot for crossings from (x, y) at horizontal distance `rh`.
    pub fn fill(&mut self, li: usize, x: f64, y: f64, rh: f64) -> &mut Vec<Span> {
        if self.slots.len() <= li {
            self.slots.resize_with(li + 1, Crossings::default);
        }
        let c = &mut self.slots[li];
        c.frame = self.frame;
        c.key = [x.to_bits(), y.to_bits()];
        c.rh = rh;
        c.spans.clear();
        &mut c.spans
    }
}

/// One step of a sun shadow ray's walk over the world grid, in walk order.
#[derive(Debug, Clone, Copy)]
pub enum SunStep {
    /// A crossing the walk reports (its exit is not behind the origin).
    Hit(Span),
    /// The end of a grid cell: where the walk leaves it, at most the recorded reach.
    CellEnd(f64),
}

/// The sun ray's walk from one 2-D point, valid for the frame it was recorded in. It covers
/// every point above that 2-D position at height 0 or more.
#[derive(Debug, Clone, Default)]
pub struct SunMemo {
    frame: u64,
    recorded: u64,
    key: [u64; 2],
    pub steps: Vec<SunStep>,
}

impl SunMemo {
    /// Forgets the walk (a new frame may use another scene or sun).
    pub fn begin_frame(&mut self) {
        self.frame += 1;
    }

    /// Whether the stored walk is this frame's from exactly (x, y).
    pub fn holds(&self, x: f64, y: f64) -> bool {
        self.frame != 0 && self.recorded == self.frame && self.key == [x.to_bits(), y.to_bits()]
    }

    /// Empties the walk for one from (x, y).
    pub fn fill(&mut self, x: f64, y: f64) -> &mut Vec<SunStep> {
        self.recorded = self.frame;
        self.key = [x.to_bits(), y.to_bits()];
        self.steps.clear();
        &mut self.steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slot_answers_only_its_point_and_frame() {
        let mut m = LampMemo::default();
        assert!(m.get(0, 1.0, 2.0).is_none());
        m.begin_frame();
        m.fill(2, 1.0, 2.0, 3.0).push(Span {
            prim: Prim::Wall(0),
            r_in: 1.0,
            r_out: 1.0,
            s: 0.5,
        });
        assert_eq!(m.get(2, 1.0, 2.0).map(|c| c.spans.len()), Some(1));
        assert!(m.get(2, 1.0, 2.000_000_1).is_none());
        assert!(m.get(1, 1.0, 2.0).is_none());
        m.begin_frame();
        assert!(m.get(2, 1.0, 2.0).is_none());
    }

    #[test]
    fn the_sun_walk_answers_only_its_point_and_frame() {
        let mut m = SunMemo::default();
        assert!(!m.holds(1.0, 2.0));
        m.begin_frame();
        m.fill(1.0, 2.0).push(SunStep::CellEnd(0.5));
        assert!(m.holds(1.0, 2.0));
        assert!(!m.holds(1.0, 2.000_000_1));
        m.begin_frame();
        assert!(!m.holds(1.0, 2.0));
    }
}
