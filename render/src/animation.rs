//! A dig as an animated GIF: frames in the palette's indices (no quantisation), each
//! shown for its share of simulated time, looping.

use std::io::Write;

use crate::canvas::Frame;
use crate::palette::PALETTE;

/// An animation being written.
pub struct Animation<W: Write> {
    encoder: gif::Encoder<W>,
    width: usize,
    height: usize,
}

impl<W: Write> Animation<W> {
    /// Starts an animation of `width` x `height` frames into `out`.
    pub fn new(out: W, width: usize, height: usize) -> Result<Self, gif::EncodingError> {
        let palette: Vec<u8> = PALETTE.iter().flatten().copied().collect();
        let (w, h) = (u16::try_from(width).unwrap_or(u16::MAX), u16::try_from(height).unwrap_or(u16::MAX));
        let mut encoder = gif::Encoder::new(out, w, h, &palette)?;
        encoder.set_repeat(gif::Repeat::Infinite)?;
        Ok(Animation { encoder, width, height })
    }

    /// Adds a frame shown for `delay_s` (in hundredths of a second, at least one).
    pub fn push(&mut self, frame: &Frame, delay_s: f64) -> Result<(), gif::EncodingError> {
        assert_eq!((frame.width, frame.height), (self.width, self.height), "every frame of an animation has its size");
        let mut g = gif::Frame::from_indexed_pixels(self.width as u16, self.height as u16, frame.pixels.clone(), None);
        g.delay = (delay_s * 100.0).round().clamp(1.0, 65535.0) as u16;
        self.encoder.write_frame(&g)
    }
}
