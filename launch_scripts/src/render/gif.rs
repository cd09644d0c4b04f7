//! Frames to an animated GIF in memory, with the `gif` crate and one global palette.
//!
//! Small files for a README: every frame is mapped to the global palette (exact for the
//! colours the painter uses, nearest for anti-aliased edges), and only the rectangle that
//! changed since the previous frame is stored, its unchanged pixels transparent, which
//! LZW packs to almost nothing. The decoder composites frames as usual (disposal `Keep`).

use std::collections::HashMap;

use ::gif::{DisposalMethod, Encoder, Frame as GifFrame, Repeat};

use super::draw::{Frame, Palette};

/// The palette index left transparent in every frame but the first.
const TRANSPARENT: u8 = 0;

/// Why an animation could not be made.
#[derive(Debug, thiserror::Error)]
pub enum AnimationError {
    #[error("GIF frames are at most 65535 px a side, got {0} × {1}")]
    Dimensions(u32, u32),
    #[error("a GIF palette holds 2 to 256 colours, got {0}")]
    Palette(usize),
    #[error("frame {index} is {got_w} × {got_h} px, the animation {want_w} × {want_h}")]
    FrameSize {
        index: usize,
        got_w: u32,
        got_h: u32,
        want_w: u32,
        want_h: u32,
    },
    #[error("GIF encoding: {0}")]
    Encoding(#[from] ::gif::EncodingError),
}

/// Maps RGB to the nearest palette colour (index 0 excluded), remembering the answers.
struct Quantiser {
    colours: Vec<[u8; 3]>,
    cache: HashMap<[u8; 3], u8>,
}

impl Quantiser {
    fn new(palette: &Palette) -> Self {
        let mut cache = HashMap::new();
        for (i, c) in palette.colours.iter().enumerate().skip(1) {
            cache.entry(*c).or_insert(i as u8);
        }
        Self {
            colours: palette.colours.clone(),
            cache,
        }
    }

    fn index(&mut self, rgb: [u8; 3]) -> u8 {
        if let Some(&i) = self.cache.get(&rgb) {
            return i;
        }
        let d2 = |c: &[u8; 3]| -> i32 {
            (0..3)
                .map(|k| (i32::from(c[k]) - i32::from(rgb[k])).pow(2))
                .sum()
        };
        let best = (1..self.colours.len())
            .min_by_key(|&i| d2(&self.colours[i]))
            .unwrap_or(1) as u8;
        self.cache.insert(rgb, best);
        best
    }
}

/// An animated GIF being assembled in memory.
pub struct Animation {
    encoder: Encoder<Vec<u8>>,
    quantiser: Quantiser,
    width_px: u16,
    height_px: u16,
    delay_cs: u16,
    previous: Option<Vec<u8>>,
    /// The last frame, held back so that it can get a longer delay.
    pending: Option<GifFrame<'static>>,
    frames: usize,
}

impl Animation {
    /// An animation of `width_px × height_px` frames shown `delay_cs` hundredths of a
    /// second each, looping forever.
    pub fn new(
        width_px: u32,
        height_px: u32,
        palette: &Palette,
        delay_cs: u16,
    ) -> Result<Self, AnimationError> {
        let (Ok(w), Ok(h)) = (u16::try_from(width_px), u16::try_from(height_px)) else {
            return Err(AnimationError::Dimensions(width_px, height_px));
        };
        if !(2..=256).contains(&palette.colours.len()) {
            return Err(AnimationError::Palette(palette.colours.len()));
        }
        let flat: Vec<u8> = palette.colours.iter().flatten().copied().collect();
        let mut encoder = Encoder::new(Vec::new(), w, h, &flat)?;
        encoder.set_repeat(Repeat::Infinite)?;
        Ok(Self {
            encoder,
            quantiser: Quantiser::new(palette),
            width_px: w,
            height_px: h,
            delay_cs,
            previous: None,
            pending: None,
            frames: 0,
        })
    }

    /// Frames added so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Add a frame.
    pub fn push(&mut self, frame: &Frame) -> Result<(), AnimationError> {
        let (w, h) = (usize::from(self.width_px), usize::from(self.height_px));
        if frame.width_px as usize != w
            || frame.height_px as usize != h
            || frame.rgb.len() != w * h * 3
        {
            return Err(AnimationError::FrameSize {
                index: self.frames,
                got_w: frame.width_px,
                got_h: frame.height_px,
                want_w: w as u32,
                want_h: h as u32,
            });
        }
        let indices: Vec<u8> = frame
            .rgb
            .chunks_exact(3)
            .map(|c| self.quantiser.index([c[0], c[1], c[2]]))
            .collect();
        let gif_frame = match &self.previous {
            None => GifFrame {
                width: self.width_px,
                height: self.height_px,
                buffer: indices.clone().into(),
                ..GifFrame::default()
            },
            Some(prev) => changed_part(prev, &indices, w, h),
        };
        self.previous = Some(indices);
        if let Some(p) = self.pending.take() {
            self.encoder.write_frame(&p)?;
        }
        self.pending = Some(GifFrame {
            delay: self.delay_cs,
            dispose: DisposalMethod::Keep,
            ..gif_frame
        });
        self.frames += 1;
        Ok(())
    }

    /// The GIF's bytes; the last frame stays `hold_last_cs` (at least its usual delay), so
    /// that a viewer sees where the loop starts again.
    pub fn finish(mut self, hold_last_cs: u16) -> Result<Vec<u8>, AnimationError> {
        if let Some(mut p) = self.pending.take() {
            p.delay = p.delay.max(hold_last_cs);
            self.encoder.write_frame(&p)?;
        }
        Ok(self.encoder.into_inner()?)
    }
}

/// The bounding box of what changed from `prev` to `next`, unchanged pixels in it
/// transparent; a 1 × 1 transparent frame when nothing changed (it still takes its time).
fn changed_part(prev: &[u8], next: &[u8], w: usize, h: usize) -> GifFrame<'static> {
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for y in 0..h {
        let row = y * w;
        let (a, b) = (&prev[row..row + w], &next[row..row + w]);
        if a == b {
            continue;
        }
        let first = a.iter().zip(b).position(|(p, q)| p != q).unwrap_or(0);
        let last = w
            - 1
            - a.iter()
                .rev()
                .zip(b.iter().rev())
                .position(|(p, q)| p != q)
                .unwrap_or(0);
        x0 = x0.min(first);
        x1 = x1.max(last);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        return GifFrame {
            width: 1,
            height: 1,
            buffer: vec![TRANSPARENT].into(),
            transparent: Some(TRANSPARENT),
            ..GifFrame::default()
        };
    }
    let mut buffer = Vec::with_capacity((x1 - x0 + 1) * (y1 - y0 + 1));
    for y in y0..=y1 {
        for x in x0..=x1 {
            let i = y * w + x;
            buffer.push(if prev[i] == next[i] {
                TRANSPARENT
            } else {
                next[i]
            });
        }
    }
    GifFrame {
        left: x0 as u16,
        top: y0 as u16,
        width: (x1 - x0 + 1) as u16,
        height: (y1 - y0 + 1) as u16,
        buffer: buffer.into(),
        transparent: Some(TRANSPARENT),
        ..GifFrame::default()
    }
}

/// A decoded animation: every frame composited onto the canvas, as a viewer shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct Decoded {
    pub width_px: u32,
    pub height_px: u32,
    /// RGBA canvases, one per frame.
    pub frames: Vec<Vec<u8>>,
    /// Delay of each frame, hundredths of a second.
    pub delays_cs: Vec<u16>,
}

/// Decode a GIF back, compositing each frame (for tests and for extracting a frame).
pub fn decode(bytes: &[u8]) -> Result<Decoded, ::gif::DecodingError> {
    let mut options = ::gif::DecodeOptions::new();
    options.set_color_output(::gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(bytes)?;
    let (w, h) = (usize::from(decoder.width()), usize::from(decoder.height()));
    let mut canvas = vec![0u8; w * h * 4];
    let mut out = Decoded {
        width_px: w as u32,
        height_px: h as u32,
        frames: Vec::new(),
        delays_cs: Vec::new(),
    };
    while let Some(f) = decoder.read_next_frame()? {
        let (fw, fh) = (usize::from(f.width), usize::from(f.height));
        let (left, top) = (usize::from(f.left), usize::from(f.top));
        for y in 0..fh {
            for x in 0..fw {
                let (cx, cy) = (left + x, top + y);
                if cx >= w || cy >= h {
                    continue;
                }
                let src = &f.buffer[(y * fw + x) * 4..(y * fw + x) * 4 + 4];
                if src[3] == 0 {
                    continue;
                }
                let dst = (cy * w + cx) * 4;
                canvas[dst..dst + 4].copy_from_slice(src);
            }
        }
        out.frames.push(canvas.clone());
        out.delays_cs.push(f.delay);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(w: u32, h: u32, dot: (u32, u32)) -> Frame {
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        let at = ((dot.1 * w + dot.0) * 3) as usize;
        rgb[at..at + 3].copy_from_slice(&[0, 114, 178]);
        Frame {
            width_px: w,
            height_px: h,
            rgb,
        }
    }

    #[test]
    fn frames_come_back_as_drawn() {
        let palette = Palette::scene();
        let mut a = Animation::new(20, 10, &palette, 10).unwrap();
        let dots = [(1, 1), (5, 3), (5, 3), (19, 9)];
        for d in dots {
            a.push(&frame(20, 10, d)).unwrap();
        }
        assert_eq!(a.frames(), 4);
        let bytes = a.finish(100).unwrap();
        let d = decode(&bytes).unwrap();
        assert_eq!((d.width_px, d.height_px), (20, 10));
        assert_eq!(d.frames.len(), 4);
        assert_eq!(d.delays_cs, [10, 10, 10, 100]);
        for (f, (x, y)) in d.frames.iter().zip(dots) {
            for py in 0..10 {
                for px in 0..20 {
                    let at = ((py * 20 + px) * 4) as usize;
                    let want: [u8; 4] = if (px, py) == (x, y) {
                        [0, 114, 178, 255]
                    } else {
                        [255, 255, 255, 255]
                    };
                    assert_eq!(f[at..at + 4], want, "pixel {px},{py} of dot {x},{y}");
                }
            }
        }
        // A wrong-sized frame is refused, not a panic.
        let mut a = Animation::new(20, 10, &palette, 10).unwrap();
        assert!(matches!(
            a.push(&frame(10, 10, (0, 0))),
            Err(AnimationError::FrameSize { .. })
        ));
        assert!(Animation::new(70_000, 10, &palette, 10).is_err());
    }
}
