//! A frame of palette indices and the shapes drawn into it: filled polygons (even-odd
//! scanlines through pixel centres), thick segments, discs and rectangles. Points are
//! in pixels, y down.

use crate::palette::PALETTE;

/// A picture: `width` x `height` palette indices, row by row from the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Width [px].
    pub width: usize,
    /// Height [px].
    pub height: usize,
    /// Palette index of each pixel, rows from the top.
    pub pixels: Vec<u8>,
}

impl Frame {
    /// A frame filled with one colour.
    pub fn new(width: usize, height: usize, fill: u8) -> Self {
        Frame { width, height, pixels: vec![fill; width * height] }
    }

    /// The frame as RGB bytes, H x W x 3, rows from the top.
    pub fn rgb(&self) -> Vec<u8> {
        let mut out = vec![0u8; self.pixels.len() * 3];
        for (rgb, &p) in out.chunks_exact_mut(3).zip(&self.pixels) {
            rgb.copy_from_slice(&PALETTE[p as usize % PALETTE.len()]);
        }
        out
    }

    /// The colour of pixel (x, y).
    pub fn at(&self, x: usize, y: usize) -> u8 {
        self.pixels[y * self.width + x]
    }

    fn span(&mut self, y: usize, x0: f64, x1: f64, c: u8) {
        // Pixels whose centres lie in [x0, x1).
        let a = (x0 - 0.5).ceil().max(0.0) as usize;
        let b = ((x1 - 0.5).ceil().min(self.width as f64)).max(0.0) as usize;
        if a < b {
            self.pixels[y * self.width + a..y * self.width + b].fill(c);
        }
    }

    /// Fills a polygon (even-odd rule).
    pub fn polygon(&mut self, pts: &[[f64; 2]], c: u8) {
        if pts.len() < 3 || pts.iter().any(|p| !(p[0].is_finite() && p[1].is_finite())) {
            return;
        }
        let (lo, hi) = pts.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| (lo.min(p[1]), hi.max(p[1])));
        let y0 = (lo - 0.5).ceil().max(0.0) as usize;
        let y1 = ((hi - 0.5).floor().min(self.height as f64 - 1.0)).max(-1.0);
        if y1 < 0.0 {
            return;
        }
        let mut xs: Vec<f64> = Vec::with_capacity(8);
        for y in y0..=y1 as usize {
            let yc = y as f64 + 0.5;
            xs.clear();
            for (i, a) in pts.iter().enumerate() {
                let b = pts[(i + 1) % pts.len()];
                if (a[1] <= yc) != (b[1] <= yc) {
                    xs.push(a[0] + (yc - a[1]) / (b[1] - a[1]) * (b[0] - a[0]));
                }
            }
            xs.sort_by(f64::total_cmp);
            for pair in xs.chunks_exact(2) {
                self.span(y, pair[0], pair[1], c);
            }
        }
    }

    /// A disc of radius `r` [px] about `c`.
    pub fn disc(&mut self, centre: [f64; 2], r: f64, c: u8) {
        if !(centre[0].is_finite() && centre[1].is_finite() && r.is_finite()) || r <= 0.0 {
            return;
        }
        let y0 = (centre[1] - r - 0.5).ceil().max(0.0) as usize;
        let y1 = (centre[1] + r - 0.5).floor().min(self.height as f64 - 1.0);
        if y1 < 0.0 {
            return;
        }
        for y in y0..=y1 as usize {
            let dy = y as f64 + 0.5 - centre[1];
            let half = (r * r - dy * dy).max(0.0).sqrt();
            self.span(y, centre[0] - half, centre[0] + half, c);
        }
    }

    /// A segment `w` pixels wide with round ends.
    pub fn segment(&mut self, a: [f64; 2], b: [f64; 2], w: f64, c: u8) {
        if !a.iter().chain(&b).all(|v| v.is_finite()) {
            return;
        }
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy);
        if len > 1e-9 {
            let (nx, ny) = (-dy / len * 0.5 * w, dx / len * 0.5 * w);
            self.polygon(&[[a[0] + nx, a[1] + ny], [b[0] + nx, b[1] + ny], [b[0] - nx, b[1] - ny], [a[0] - nx, a[1] - ny]], c);
        }
        self.disc(a, 0.5 * w, c);
        self.disc(b, 0.5 * w, c);
    }

    /// An axis-aligned rectangle from (x0, y0) to (x1, y1) [px].
    pub fn rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, c: u8) {
        self.polygon(&[[x0, y0], [x1, y0], [x1, y1], [x0, y1]], c);
    }

    /// An arrow from `a` to `b`, shaft `w` pixels wide.
    pub fn arrow(&mut self, a: [f64; 2], b: [f64; 2], w: f64, c: u8) {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy);
        if len < 1.0 {
            return;
        }
        let (ux, uy) = (dx / len, dy / len);
        let head = (3.0 * w).min(0.5 * len);
        let base = [b[0] - ux * head, b[1] - uy * head];
        self.segment(a, base, w, c);
        let (nx, ny) = (-uy * head * 0.6, ux * head * 0.6);
        self.polygon(&[b, [base[0] + nx, base[1] + ny], [base[0] - nx, base[1] - ny]], c);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_fills_the_pixels_whose_centres_it_covers() {
        let mut f = Frame::new(10, 10, 0);
        f.rect(2.0, 3.0, 5.0, 7.0, 1);
        let filled = f.pixels.iter().filter(|&&p| p == 1).count();
        assert_eq!(filled, 3 * 4);
        assert_eq!(f.at(2, 3), 1);
        assert_eq!(f.at(5, 3), 0);
        assert_eq!(f.at(4, 6), 1);
        assert_eq!(f.at(4, 7), 0);
    }

    #[test]
    fn shapes_outside_or_not_finite_draw_nothing_and_never_panic() {
        let mut f = Frame::new(8, 8, 0);
        f.rect(-50.0, -50.0, -10.0, -10.0, 1);
        f.disc([100.0, 100.0], 5.0, 1);
        f.polygon(&[[f64::NAN, 0.0], [1.0, 1.0], [2.0, 0.0]], 1);
        f.segment([f64::INFINITY, 0.0], [1.0, 1.0], 2.0, 1);
        assert!(f.pixels.iter().all(|&p| p == 0));
        f.disc([4.0, 4.0], 100.0, 1);
        assert!(f.pixels.iter().all(|&p| p == 1));
    }

    #[test]
    fn a_disc_covers_about_its_area() {
        let mut f = Frame::new(100, 100, 0);
        f.disc([50.0, 50.0], 20.0, 1);
        let filled = f.pixels.iter().filter(|&&p| p == 1).count() as f64;
        let area = std::f64::consts::PI * 400.0;
        assert!((filled - area).abs() < 0.02 * area, "{filled} vs {area}");
    }
}
