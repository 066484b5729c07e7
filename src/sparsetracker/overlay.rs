// SPDX-License-Identifier: MIT OR Apache-2.0
//! Drawing into a writable frame of any accepted format: the box outline and an occlusion
//! gauge. One routine walks every component through the format description (plane, offset,
//! pixel stride, subsampling, depth), so there is no per-format kernel. Formats without a
//! fixed place per sample (v210, ...) are drawn on an unpacked copy ([`draw_on`]).

use gst_video::prelude::*;

use super::engine::TargetResult;
use super::frame;
use crate::tracking::BBox;

/// What the drawing routines draw on: a frame written in place, or a list of filled
/// rectangles that [`draw_on`] paints row by row into the formats that are not.
pub enum Surface<'a, 'b> {
    Frame(&'a mut gst_video::VideoFrameRef<&'b mut gst::BufferRef>),
    List {
        width: u32,
        height: u32,
        rects: &'a mut Vec<(Rect, Colour)>,
    },
}

impl Surface<'_, '_> {
    pub fn width(&self) -> u32 {
        match self {
            Surface::Frame(f) => f.width(),
            Surface::List { width, .. } => *width,
        }
    }

    pub fn height(&self) -> u32 {
        match self {
            Surface::Frame(f) => f.height(),
            Surface::List { height, .. } => *height,
        }
    }
}

/// What [`draw_on`] keeps between frames so drawing does not allocate each time.
#[derive(Debug, Default)]
pub struct Canvas {
    rects: Vec<(Rect, Colour)>,
    line: Vec<u8>,
}

/// Runs `draw` on `frame`: in place for the formats [`frame::is_direct`] accepts; otherwise
/// the rectangles it fills are collected, and each row they cover is unpacked by GStreamer's
/// own function (to AYUV, AYUV64, ARGB or ARGB64, as videoconvert does), painted, and packed
/// back, so the rows and pixels not drawn are left as they are.
pub fn draw_on(
    frame: &mut gst_video::VideoFrameRef<&mut gst::BufferRef>,
    canvas: &mut Canvas,
    draw: impl FnOnce(&mut Surface),
) -> Result<(), String> {
    let finfo = frame.format_info();
    if frame::is_direct(&finfo) {
        draw(&mut Surface::Frame(frame));
        return Ok(());
    }
    let (w, h) = (frame.width(), frame.height());
    canvas.rects.clear();
    draw(&mut Surface::List {
        width: w,
        height: h,
        rects: &mut canvas.rects,
    });
    let n = finfo.n_planes() as usize;
    let strides = frame.plane_stride().to_vec();
    let rows = frame::Rows::new(&finfo, w, &strides)?;
    let ps = rows.pixel_bytes();
    let wide = ps == 8;
    canvas.line.resize(w as usize * ps, 0);
    let site = frame.info().chroma_site();
    let rgb = finfo.is_rgb();
    let (y0, y1) = canvas
        .rects
        .iter()
        .fold((i64::MAX, i64::MIN), |(a, b), (r, _)| {
            (a.min(r.y0), b.max(r.y1))
        });
    for y in y0.max(0)..y1.min(i64::from(h)) {
        let spans = canvas.rects.iter().filter(|(r, _)| r.y0 <= y && y < r.y1);
        if spans.clone().next().is_none() {
            continue;
        }
        {
            let planes = (0..n as u32)
                .map(|p| frame.plane_data(p).map_err(|e| e.to_string()))
                .collect::<Result<Vec<&[u8]>, String>>()?;
            rows.unpack(&planes, y as u32, &mut canvas.line)?;
        }
        for (r, colour) in spans {
            let c = if rgb { colour.rgb } else { colour.yuv };
            let argb = [255, c[0], c[1], c[2]];
            // the rectangles are clipped to the frame, so x < w and every index is in the line
            for x in r.x0.max(0) as usize..r.x1.min(i64::from(w)).max(0) as usize {
                let px = &mut canvas.line[x * ps..(x + 1) * ps];
                for (k, &v) in argb.iter().enumerate() {
                    if wide {
                        px[2 * k..2 * k + 2].copy_from_slice(&(u16::from(v) * 257).to_ne_bytes());
                    } else {
                        px[k] = v;
                    }
                }
            }
        }
        let mut planes: Vec<&mut [u8]> = frame.planes_data_mut().into_iter().take(n).collect();
        rows.pack(&canvas.line, &mut planes, site, y as u32)?;
    }
    Ok(())
}

/// A colour given per colour model; alpha is always opaque.
#[derive(Debug, Clone, Copy)]
pub struct Colour {
    pub rgb: [u8; 3],
    pub yuv: [u8; 3],
    pub grey: u8,
}

impl Colour {
    /// The colour of `r, g, b` in every model: Y'CbCr by BT.601 (full range, 16-bit fixed
    /// point, truncated), grey = Y'. The named colours above set their grey by hand instead,
    /// for contrast on grey video.
    pub const fn from_rgb(r: u8, g: u8, b: u8) -> Colour {
        let (r, g, b) = (r as i32, g as i32, b as i32);
        let y = (19595 * r + 38470 * g + 7471 * b) >> 16;
        let u = 128 + ((-11059 * r - 21709 * g + 32768 * b) >> 16);
        let v = 128 + ((32768 * r - 27439 * g - 5329 * b) >> 16);
        Colour {
            rgb: [r as u8, g as u8, b as u8],
            yuv: [byte(y), byte(u), byte(v)],
            grey: byte(y),
        }
    }
}

const fn byte(v: i32) -> u8 {
    if v < 0 {
        0
    } else if v > 255 {
        255
    } else {
        v as u8
    }
}

pub const BOX: Colour = Colour {
    rgb: [0, 255, 0],
    yuv: [149, 43, 21],
    grey: 255,
};

pub const OCCLUSION: Colour = Colour {
    rgb: [255, 0, 0],
    yuv: [76, 84, 255],
    grey: 0,
};

pub const SELECTION: Colour = Colour {
    rgb: [255, 255, 0],
    yuv: [226, 0, 149],
    grey: 192,
};

/// The last box of a lost target (drawn dashed).
pub const LOST: Colour = Colour {
    rgb: [255, 128, 0],
    yuv: [151, 44, 201],
    grey: 128,
};

/// Colours of tracks by id (with max-targets > 1): track 1 has the single target's green,
/// the others cycle through colours far from it and from each other.
const TRACK_COLOURS: [Colour; 8] = [
    BOX,
    Colour::from_rgb(0, 160, 255),
    Colour::from_rgb(255, 0, 255),
    Colour::from_rgb(255, 255, 0),
    Colour::from_rgb(0, 255, 255),
    Colour::from_rgb(255, 96, 96),
    Colour::from_rgb(160, 96, 255),
    Colour::from_rgb(255, 255, 255),
];

/// The colour of track `id` (ids from 1; 0 gets track 1's).
pub fn track_colour(id: u64) -> Colour {
    TRACK_COLOURS[(id.saturating_sub(1) % TRACK_COLOURS.len() as u64) as usize]
}

/// Pixel-space rectangle, `x0..x1` × `y0..y1` (exclusive ends).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    pub x0: i64,
    pub y0: i64,
    pub x1: i64,
    pub y1: i64,
}

impl Rect {
    /// The pixels a box covers (rounded outwards), with every coordinate first clamped to a
    /// margin around the `width`×`height` frame: any input, even ±1e30 or NaN, gives small
    /// integers, so the drawing arithmetic cannot overflow.
    pub fn covering(b: &BBox, width: u32, height: u32) -> Rect {
        Self::corners(
            b.x as f64,
            b.y as f64,
            (b.x + b.w) as f64,
            (b.y + b.h) as f64,
            width,
            height,
        )
    }

    /// The rectangle spanned by two corners in any order, clamped as in [`Rect::covering`].
    pub fn corners(xa: f64, ya: f64, xb: f64, yb: f64, width: u32, height: u32) -> Rect {
        let cx = |v: f64| clamp_coord(v, width);
        let cy = |v: f64| clamp_coord(v, height);
        let (x0, x1) = (cx(xa.min(xb)).floor(), cx(xa.max(xb)).ceil());
        let (y0, y1) = (cy(ya.min(yb)).floor(), cy(ya.max(yb)).ceil());
        Rect {
            x0: x0 as i64,
            y0: y0 as i64,
            x1: x1 as i64,
            y1: y1 as i64,
        }
    }
}

/// `v` clamped to [-16, size + 16] (NaN to 0): outside the frame by a little, never by much.
fn clamp_coord(v: f64, size: u32) -> f64 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(-16.0, size as f64 + 16.0)
    }
}

fn component_value(finfo: &gst_video::VideoFormatInfo, c: usize, colour: &Colour) -> u8 {
    if finfo.is_rgb() {
        if c < 3 {
            colour.rgb[c]
        } else {
            255
        }
    } else if finfo.is_yuv() {
        if c < 3 {
            colour.yuv[c]
        } else {
            255
        }
    } else {
        colour.grey
    }
}

/// Fills `r` (clipped to the frame) with `colour`.
pub fn fill_rect(s: &mut Surface, r: Rect, colour: &Colour) {
    let (fw, fh) = (i64::from(s.width()), i64::from(s.height()));
    let r = Rect {
        x0: r.x0.clamp(0, fw),
        y0: r.y0.clamp(0, fh),
        x1: r.x1.clamp(0, fw),
        y1: r.y1.clamp(0, fh),
    };
    if r.x1 <= r.x0 || r.y1 <= r.y0 {
        return;
    }
    match s {
        Surface::Frame(frame) => fill_frame_rect(frame, r, colour),
        Surface::List { rects, .. } => rects.push((r, *colour)),
    }
}

/// [`fill_rect`] in place: every component through the format description.
fn fill_frame_rect(
    frame: &mut gst_video::VideoFrameRef<&mut gst::BufferRef>,
    r: Rect,
    colour: &Colour,
) {
    let finfo = frame.format_info();
    let strides: Vec<i32> = frame.plane_stride().to_vec();
    for c in 0..finfo.n_components() as usize {
        let plane = finfo.plane()[c];
        let poff = finfo.poffset()[c] as usize;
        let ps = finfo.pixel_stride()[c] as usize;
        let (ws, hs) = (finfo.w_sub()[c], finfo.h_sub()[c]);
        let wide = finfo.depth()[c] > 8;
        let value = component_value(&finfo, c, colour);
        // a 16-bit word: the 8-bit colour scaled to the component's depth, at its shift, in
        // the format's byte order (GRAY16: v * 257; I420_10: v * 1023 / 255; P010: that << 6)
        let depth = finfo.depth()[c].clamp(9, 16);
        let word = ((u32::from(value) * 257) >> (16 - depth) << finfo.shift()[c].min(15)) as u16;
        let word = if finfo.is_le() {
            word.to_le_bytes()
        } else {
            word.to_be_bytes()
        };
        let stride = strides[plane as usize] as usize;
        // component-space bounds, rounding outwards so thin lines survive subsampling
        let cx0 = (r.x0 >> ws) as usize;
        let cy0 = (r.y0 >> hs) as usize;
        let cx1 = ((r.x1 + (1 << ws) - 1) >> ws) as usize;
        let cy1 = ((r.y1 + (1 << hs) - 1) >> hs) as usize;
        let Ok(data) = frame.plane_data_mut(plane) else {
            continue;
        };
        for y in cy0..cy1 {
            for x in cx0..cx1 {
                let o = y * stride + x * ps + poff;
                if wide {
                    if let Some(px) = data.get_mut(o..o + 2) {
                        px.copy_from_slice(&word);
                    }
                } else if let Some(px) = data.get_mut(o) {
                    *px = value;
                }
            }
        }
    }
}

/// Outline of `r`, `t` pixels thick, inside `r`.
pub fn outline(frame: &mut Surface, r: Rect, t: i64, colour: &Colour) {
    let t = t.max(1);
    let sides = [
        Rect { y1: r.y0 + t, ..r },
        Rect { y0: r.y1 - t, ..r },
        Rect { x1: r.x0 + t, ..r },
        Rect { x0: r.x1 - t, ..r },
    ];
    for s in sides {
        fill_rect(frame, s, colour);
    }
}

/// Outline of `r` in dashes of `dash` pixels (and as long gaps), `t` pixels thick.
pub fn dashed_outline(frame: &mut Surface, r: Rect, t: i64, dash: i64, colour: &Colour) {
    let (t, dash) = (t.max(1), dash.max(1));
    let mut x = r.x0;
    while x < r.x1 {
        let x1 = (x + dash).min(r.x1);
        fill_rect(
            frame,
            Rect {
                x0: x,
                x1,
                y0: r.y0,
                y1: r.y0 + t,
            },
            colour,
        );
        fill_rect(
            frame,
            Rect {
                x0: x,
                x1,
                y0: r.y1 - t,
                y1: r.y1,
            },
            colour,
        );
        x += 2 * dash;
    }
    let mut y = r.y0;
    while y < r.y1 {
        let y1 = (y + dash).min(r.y1);
        fill_rect(
            frame,
            Rect {
                x0: r.x0,
                x1: r.x0 + t,
                y0: y,
                y1,
            },
            colour,
        );
        fill_rect(
            frame,
            Rect {
                x0: r.x1 - t,
                x1: r.x1,
                y0: y,
                y1,
            },
            colour,
        );
        y += 2 * dash;
    }
}

/// `text` in the 8×8 bitmap font, scaled by `scale`, with its top-left corner at (x, y) and
/// a dark background so it reads on any picture.
pub fn text(frame: &mut Surface, x: i64, y: i64, scale: i64, text: &str, colour: &Colour) {
    let s = scale.max(1);
    let len = text.chars().count() as i64;
    let back = Rect {
        x0: x,
        y0: y,
        x1: x + len * 8 * s + 2 * s,
        y1: y + 8 * s + 2 * s,
    };
    fill_rect(frame, back, &LABEL_BACKGROUND);
    for (i, ch) in text.chars().enumerate() {
        // ASCII only (the label is "#id confidence")
        let Some(glyph) = font8x8::legacy::BASIC_LEGACY.get(ch as usize) else {
            continue;
        };
        let gx = x + s + i as i64 * 8 * s;
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) != 0 {
                    let px = gx + col * s;
                    let py = y + s + row as i64 * s;
                    fill_rect(
                        frame,
                        Rect {
                            x0: px,
                            y0: py,
                            x1: px + s,
                            y1: py + s,
                        },
                        colour,
                    );
                }
            }
        }
    }
}

const LABEL_BACKGROUND: Colour = Colour {
    rgb: [0, 0, 0],
    yuv: [16, 128, 128],
    grey: 0,
};

/// Line thickness for a frame: 2 px, more on large frames.
pub fn thickness(width: u32, height: u32) -> i64 {
    (width.max(height) as i64 / 400).max(2)
}

/// The glyph scale of labels (8 px glyphs times this): 16 px at 720p, 24 px at 1080p, so a
/// label reads at the size the video is watched at.
pub fn label_scale(width: u32, height: u32) -> i64 {
    (width.min(height) as i64 / 360).max(1)
}

/// The tracked box; with `occlusion` a red gauge along the inside of the top edge whose
/// length is the occluded fraction of the target template.
pub fn draw_target(frame: &mut Surface, r: Rect, occlusion: Option<f32>) {
    let t = thickness(frame.width(), frame.height());
    outline(frame, r, t, &BOX);
    if let Some(occ) = occlusion {
        let len = ((r.x1 - r.x0) as f32 * occ.clamp(0.0, 1.0)).round() as i64;
        if len > 0 {
            let gauge = Rect {
                x0: r.x0,
                y0: r.y0 + t,
                x1: r.x0 + len,
                y1: (r.y0 + 3 * t).min(r.y1),
            };
            fill_rect(frame, gauge, &OCCLUSION);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_from_rgb_follow_bt601_full_range() {
        for (r, g, b) in [
            (0, 160, 255),
            (255, 96, 96),
            (0, 0, 0),
            (255, 255, 255),
            (12, 200, 7),
        ] {
            let c = Colour::from_rgb(r, g, b);
            let (r, g, b) = (r as f64, g as f64, b as f64);
            let want = [
                0.299 * r + 0.587 * g + 0.114 * b,
                128.0 - 0.168736 * r - 0.331264 * g + 0.5 * b,
                128.0 + 0.5 * r - 0.418688 * g - 0.081312 * b,
            ];
            for (got, want) in c.yuv.iter().zip(want) {
                assert!(
                    (*got as f64 - want.clamp(0.0, 255.0)).abs() < 1.0,
                    "{c:?} vs {want}"
                );
            }
            assert_eq!(c.grey, c.yuv[0]);
        }
    }

    #[test]
    fn rectangles_from_any_coordinates_are_small_integers() {
        // a mouse drag from -1e30 to 1e30 (and NaN) used to overflow i64 arithmetic here
        for (a, b) in [
            (-1e30, 1e30),
            (f64::NAN, 5.0),
            (f64::NEG_INFINITY, f64::INFINITY),
        ] {
            let r = Rect::corners(a, a, b, b, 640, 360);
            for v in [r.x0, r.x1] {
                assert!((-16..=656).contains(&v), "{r:?}");
            }
            for v in [r.y0, r.y1] {
                assert!((-16..=376).contains(&v), "{r:?}");
            }
            // the outline's offsets (thickness, dashes) cannot overflow from there
            assert!(r.x0.checked_sub(1000).is_some() && r.y1.checked_add(1000).is_some());
        }
        let r = Rect::covering(&BBox::new(1.2, 2.7, 10.0, 10.0), 64, 48);
        assert_eq!(
            r,
            Rect {
                x0: 1,
                y0: 2,
                x1: 12,
                y1: 13
            }
        );
    }
}

/// How [`paint_targets`] draws.
#[derive(Debug, Clone, Copy)]
pub struct Style {
    /// One target (max-targets=1): the tracker's colours, its occlusion mask and bar, lost
    /// in grey. Otherwise each target in its own colour.
    pub single: bool,
    /// The occluded template cells and the occlusion bar (one target).
    pub mask: bool,
    /// `#id confidence` or `#id lost` above each box.
    pub labels: bool,
}

/// The targets of a frame: tracked ones outlined, lost ones dashed where last tracked, then
/// the labels (after every box, so no box is drawn over another track's label).
pub fn paint_targets(vf: &mut Surface, targets: &[TargetResult], style: Style, fw: u32, fh: u32) {
    let t = thickness(fw, fh);
    let scale = label_scale(fw, fh);
    let colour = |target: &TargetResult| match (style.single, target.tracking()) {
        (true, true) => BOX,
        (true, false) => LOST,
        (false, _) => track_colour(target.id),
    };
    for target in targets {
        let r = Rect::covering(&target.bbox, fw, fh);
        match (style.single, target.tracking()) {
            (true, true) => {
                for c in &target.mask_cells {
                    fill_rect(vf, Rect::covering(c, fw, fh), &OCCLUSION);
                }
                draw_target(vf, r, style.mask.then_some(target.occlusion));
            }
            (false, true) => outline(vf, r, t, &colour(target)),
            (_, false) => dashed_outline(vf, r, t, 4 * t, &colour(target)),
        }
    }
    if style.labels {
        for target in targets {
            let r = Rect::covering(&target.bbox, fw, fh);
            let text = if target.tracking() {
                format!("#{} {:.2}", target.id, target.confidence)
            } else {
                format!("#{} lost", target.id)
            };
            let (x, y) = (r.x0, (r.y0 - 10 * scale - t).max(0));
            self::text(vf, x, y, scale, &text, &colour(target));
        }
    }
}
