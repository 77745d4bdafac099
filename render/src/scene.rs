//! The side view: a window of the ground frame fixed by the machine's reach and the
//! pile's toe (so successive frames of a dig line up), sky, floor, pile or fragments,
//! the machine (drawn proportions: wheels a quarter of the wheelbase across, a body
//! over the axles, not the machine's outline), boom and bucket at their true
//! geometry with the payload as the bucket's fill, and two arrows at the lip: the
//! pile's horizontal reaction (red) and the floor's upward reaction (blue), one
//! bucket-reach long at a force of half the machine's weight. Two gauges along the
//! top: the bucket's fill against its heaped capacity, and the lip's contact.

use loader_gym_plant::View;

use crate::canvas::Frame;
use crate::palette::colour::*;

/// Smallest and largest frame side [px].
pub const SIDE_PX: (usize, usize) = (32, 2048);

/// A frame's size [px].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    /// Width [px].
    pub width: usize,
    /// Height [px].
    pub height: usize,
}

/// A size out of range, naming the side.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SizeError(pub String);

impl std::fmt::Display for SizeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SizeError {}

impl Size {
    /// The default frame: 480 x 240 px.
    pub const DEFAULT: Size = Size { width: 480, height: 240 };

    /// A size with both sides in `SIDE_PX`.
    pub fn new(width: usize, height: usize) -> Result<Size, SizeError> {
        for (name, v) in [("width", width), ("height", height)] {
            if !(SIDE_PX.0..=SIDE_PX.1).contains(&v) {
                return Err(SizeError(format!("{name} = {v}: allowed {} to {} pixels", SIDE_PX.0, SIDE_PX.1)));
            }
        }
        Ok(Size { width, height })
    }
}

/// Ground frame [m] to pixels.
struct Window {
    x0: f64,
    z0: f64,
    px_per_m: f64,
    height: f64,
}

impl Window {
    fn of(v: &View, size: Size) -> Self {
        let reach = v.wheelbase_m + v.boom_length_m;
        let x0 = v.toe_x_m - 2.6 * reach;
        let px_per_m = size.width as f64 / (4.0 * reach);
        // The floor a sixth of the way up from the bottom.
        let z0 = -(size.height as f64 / 6.0) / px_per_m;
        Window { x0, z0, px_per_m, height: size.height as f64 }
    }

    fn px(&self, p: [f64; 2]) -> [f64; 2] {
        [(p[0] - self.x0) * self.px_per_m, self.height - (p[1] - self.z0) * self.px_per_m]
    }

    fn len(&self, m: f64) -> f64 {
        m * self.px_per_m
    }
}

fn lerp(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]
}

/// Below a polyline down to the frame's bottom edge.
fn under(w: &Window, line: &[[f64; 2]], bottom: f64) -> Vec<[f64; 2]> {
    let mut pts: Vec<[f64; 2]> = line.iter().map(|&p| w.px(p)).collect();
    if let (Some(first), Some(last)) = (pts.first().copied(), pts.last().copied()) {
        pts.push([last[0], bottom]);
        pts.push([first[0], bottom]);
    }
    pts
}

/// Draws `v` into a new frame of `size`.
pub fn draw(v: &View, size: Size) -> Frame {
    let mut f = Frame::new(size.width, size.height, SKY);
    let w = Window::of(v, size);
    let bottom = size.height as f64 + 1.0;
    // Pile behind the machine's parts, floor over the pile's foot.
    if !v.pile_surface.is_empty() {
        f.polygon(&under(&w, &v.pile_surface, bottom), PILE);
    }
    for d in &v.fragments {
        f.disc(w.px([d.x_m, d.z_m]), w.len(d.radius_m).max(0.7), if d.oversize { OVERSIZE } else { FRAGMENT });
    }
    f.polygon(&under(&w, &v.floor, bottom), GROUND);
    machine(&mut f, &w, v);
    forces(&mut f, &w, v);
    gauges(&mut f, v);
    f
}

fn machine(f: &mut Frame, w: &Window, v: &View) {
    let wb = v.wheelbase_m;
    let r = 0.25 * wb;
    let up = |p: [f64; 2], dz: f64| [p[0], p[1] + dz];
    let (front, rear) = (up(v.front_axle, r), up(v.rear_axle, r));
    // Body: from behind the rear wheel to just ahead of the front axle, from the
    // axles up to the boom pivot's height, with a cab over the rear half.
    let base = 0.5 * (front[1] + rear[1]);
    let top = v.boom_pivot[1].max(base + 0.8 * r);
    let body = [[rear[0] - 1.3 * r, base], [front[0] + 0.2 * r, base], [front[0] + 0.2 * r, top], [rear[0] - 1.3 * r, top]];
    f.polygon(&body.map(|p| w.px(p)), BODY);
    let cab = [[rear[0] - 0.4 * r, top], [rear[0] + 1.6 * r, top], [rear[0] + 1.4 * r, top + 1.6 * r], [rear[0] - 0.3 * r, top + 1.6 * r]];
    f.polygon(&cab.map(|p| w.px(p)), BODY);
    for c in [front, rear] {
        f.disc(w.px(c), w.len(r), TYRE);
        f.disc(w.px(c), w.len(0.4 * r), BUCKET);
    }
    // Boom, then the bucket: pivot, heel and lip, filled up to its fill.
    let boom_w = w.len(0.12 * v.boom_length_m).max(2.0);
    f.segment(w.px(v.boom_pivot), w.px(v.bucket_pivot), boom_w, BOOM);
    let (p, h, l, top) = (v.bucket_pivot, v.heel, v.lip, v.back_top);
    let fill = v.fill.clamp(0.0, 1.25);
    if fill > 0.0 {
        // Material on the floor (heel to lip) against the back wall, its height
        // growing with the square root of the fill (a triangle's area).
        let t = (fill / 1.25).sqrt();
        f.polygon(&[h, l, lerp(l, top, 0.5 * t), lerp(h, top, t)].map(|q| w.px(q)), PAYLOAD);
    }
    let wall = w.len(0.05 * v.boom_length_m).max(2.0);
    f.segment(w.px(top), w.px(h), wall, BUCKET);
    f.segment(w.px(h), w.px(l), wall, BUCKET);
    f.segment(w.px(top), w.px(p), wall, BUCKET);
    f.disc(w.px(p), 1.2 * wall, BUCKET);
}

fn forces(f: &mut Frame, w: &Window, v: &View) {
    if v.weight_n.is_nan() || v.weight_n <= 0.0 {
        return;
    }
    // Half the machine's weight draws one bucket-reach long.
    let per_n = v.boom_length_m / (0.5 * v.weight_n);
    let lip = v.lip;
    let width = (w.len(0.04 * v.boom_length_m)).max(2.0);
    let [pile, floor] = v.reaction_n;
    if pile.abs() * per_n > 0.02 {
        f.arrow(w.px(lip), w.px([lip[0] - pile * per_n, lip[1]]), width, PILE_FORCE);
    }
    if floor.abs() * per_n > 0.02 {
        f.arrow(w.px(lip), w.px([lip[0], lip[1] + floor * per_n]), width, FLOOR_FORCE);
    }
}

fn gauges(f: &mut Frame, v: &View) {
    let (fw, fh) = (f.width as f64, f.height as f64);
    let (x0, y0, bw, bh) = (0.03 * fw, 0.04 * fh, 0.3 * fw, (0.04 * fh).max(3.0));
    f.rect(x0, y0, x0 + bw, y0 + bh, GAUGE);
    f.rect(x0, y0, x0 + bw * (v.fill / 1.25).clamp(0.0, 1.0), y0 + bh, GAUGE_FILL);
    // The heaped capacity's mark.
    let mark = x0 + bw / 1.25;
    f.rect(mark - 0.5, y0 - 0.3 * bh, mark + 0.5, y0 + 1.3 * bh, TYRE);
    let lx = x0 + bw + 0.02 * fw;
    f.rect(lx, y0, lx + bh, y0 + bh, if v.in_pile { PILE_FORCE } else { GAUGE });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_out_of_range_name_the_side() {
        assert_eq!(Size::new(10, 100).unwrap_err().0, "width = 10: allowed 32 to 2048 pixels");
        assert_eq!(Size::new(100, 5000).unwrap_err().0, "height = 5000: allowed 32 to 2048 pixels");
        assert!(Size::new(32, 2048).is_ok());
    }
}
