// SPDX-License-Identifier: MIT OR Apache-2.0
//! Mapped video frame -> the core's grey [`LumaView`], for every format the element accepts.
//!
//! YUV and GRAY8 frames hand plane 0 over directly (stride kept, no copy). GRAY16 samples are
//! byte-swapped as needed into a reusable buffer, and packed RGB is turned into grey there
//! exactly as videoconvert computes Y (see [`RgbLuma`]), so the same picture gives the same
//! grey, and the same boxes, in every format.

use gst_video::prelude::*;
use gst_video::VideoFormat;

use crate::tracking::LumaView;

/// Formats the element accepts, in caps order.
pub const FORMATS: &[VideoFormat] = &[
    VideoFormat::I420,
    VideoFormat::Yv12,
    VideoFormat::Nv12,
    VideoFormat::Nv21,
    VideoFormat::Y42b,
    VideoFormat::Y444,
    VideoFormat::Gray8,
    VideoFormat::Gray16Le,
    VideoFormat::Gray16Be,
    VideoFormat::Rgb,
    VideoFormat::Bgr,
    VideoFormat::Rgbx,
    VideoFormat::Bgrx,
    VideoFormat::Xrgb,
    VideoFormat::Xbgr,
    VideoFormat::Rgba,
    VideoFormat::Bgra,
    VideoFormat::Argb,
    VideoFormat::Abgr,
];

/// The luma videoconvert (GStreamer 1.22) writes when it converts RGB to a YUV format whose
/// caps leave the colorimetry to it: limited range (16-235), the BT.601 matrix up to 576 lines
/// and BT.709 above, in 8-bit integer arithmetic with coefficients round(K x 219/255 x 256)
/// and a truncating shift. Measured bit-exact against videoconvert on random RGB frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RgbLuma {
    r: u32,
    g: u32,
    b: u32,
}

impl RgbLuma {
    pub const BT601: RgbLuma = RgbLuma {
        r: 66,
        g: 129,
        b: 25,
    };
    pub const BT709: RgbLuma = RgbLuma {
        r: 47,
        g: 157,
        b: 16,
    };

    /// The matrix videoconvert picks for a frame `height` lines high.
    pub fn for_height(height: usize) -> RgbLuma {
        if height > 576 {
            Self::BT709
        } else {
            Self::BT601
        }
    }

    #[inline]
    pub fn luma(self, r: u8, g: u8, b: u8) -> u8 {
        // at most (66 + 129 + 25) x 255 + 4096 < 2^16, and the result is at most 235
        ((self.r * r as u32 + self.g * g as u32 + self.b * b as u32 + (16 << 8)) >> 8) as u8
    }
}

/// Reusable conversion buffers, kept in the element state so no frame allocates.
#[derive(Debug, Default)]
pub struct Scratch {
    grey8: Vec<u8>,
    grey16: Vec<u16>,
}

/// A grey view of `frame`: borrowed from plane 0 when the format has a luma plane, otherwise
/// converted into `scratch`.
pub fn luma_view<'a>(
    frame: &'a gst_video::VideoFrameRef<&gst::BufferRef>,
    scratch: &'a mut Scratch,
) -> Result<LumaView<'a>, String> {
    let width = frame.width() as usize;
    let height = frame.height() as usize;
    let finfo = frame.format_info();
    let format = frame.format();
    let err = |e: &dyn std::fmt::Display| format!("{format:?} {width}x{height}: {e}");
    match format {
        VideoFormat::I420
        | VideoFormat::Yv12
        | VideoFormat::Nv12
        | VideoFormat::Nv21
        | VideoFormat::Y42b
        | VideoFormat::Y444
        | VideoFormat::Gray8 => {
            let stride = frame.plane_stride()[0] as usize;
            let data = frame.plane_data(0).map_err(|e| err(&e))?;
            LumaView::from_u8(data, width, height, stride).map_err(|e| err(&e))
        }
        VideoFormat::Gray16Le | VideoFormat::Gray16Be => {
            let stride = frame.plane_stride()[0] as usize;
            let data = frame.plane_data(0).map_err(|e| err(&e))?;
            let le = finfo.is_le();
            scratch.grey16.clear();
            scratch.grey16.reserve(width * height);
            for row in data.chunks(stride).take(height) {
                let row = row.get(..width * 2).ok_or_else(|| err(&"short row"))?;
                scratch.grey16.extend(row.chunks_exact(2).map(|b| {
                    if le {
                        u16::from_le_bytes([b[0], b[1]])
                    } else {
                        u16::from_be_bytes([b[0], b[1]])
                    }
                }));
            }
            if scratch.grey16.len() != width * height {
                return Err(err(&"short plane"));
            }
            LumaView::from_u16(&scratch.grey16, width, height, width).map_err(|e| err(&e))
        }
        _ if finfo.is_rgb() => {
            let stride = frame.plane_stride()[0] as usize;
            let data = frame.plane_data(0).map_err(|e| err(&e))?;
            let ps = finfo.pixel_stride()[0] as usize;
            let off = finfo.poffset();
            let (r, g, b) = (off[0] as usize, off[1] as usize, off[2] as usize);
            let m = RgbLuma::for_height(height);
            scratch.grey8.clear();
            scratch.grey8.reserve(width * height);
            for row in data.chunks(stride).take(height) {
                let row = row.get(..width * ps).ok_or_else(|| err(&"short row"))?;
                scratch
                    .grey8
                    .extend(row.chunks_exact(ps).map(|p| m.luma(p[r], p[g], p[b])));
            }
            if scratch.grey8.len() != width * height {
                return Err(err(&"short plane"));
            }
            LumaView::from_u8(&scratch.grey8, width, height, width).map_err(|e| err(&e))
        }
        _ => Err(err(&"unsupported format")),
    }
}

#[cfg(test)]
mod tests {
    use super::RgbLuma;

    #[test]
    fn rgb_luma_is_limited_range_and_follows_the_frame_height() {
        for m in [RgbLuma::BT601, RgbLuma::BT709] {
            assert_eq!(m.luma(0, 0, 0), 16);
            assert_eq!(m.luma(255, 255, 255), 235);
        }
        assert_eq!(RgbLuma::for_height(576), RgbLuma::BT601);
        assert_eq!(RgbLuma::for_height(720), RgbLuma::BT709);
        // values read from videoconvert (RGB -> I420, 320x240 and 1280x720)
        assert_eq!(RgbLuma::BT601.luma(200, 30, 90), 91);
        assert_eq!(RgbLuma::BT709.luma(200, 30, 90), 76);
    }
}
