// SPDX-License-Identifier: MIT OR Apache-2.0
//! Mapped video frame -> the core's grey [`LumaView`], for every format the element accepts.
//!
//! YUV and GRAY8 frames hand plane 0 over directly (stride kept, no copy). GRAY16 samples are
//! byte-swapped as needed into a reusable buffer, and packed RGB is turned into grey there with
//! the BT.601 weights (77, 150, 29) / 256, which sum to 256 so a grey RGB pixel keeps its value.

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
            scratch.grey8.clear();
            scratch.grey8.reserve(width * height);
            for row in data.chunks(stride).take(height) {
                let row = row.get(..width * ps).ok_or_else(|| err(&"short row"))?;
                scratch.grey8.extend(row.chunks_exact(ps).map(|p| {
                    ((77 * p[r] as u32 + 150 * p[g] as u32 + 29 * p[b] as u32) >> 8) as u8
                }));
            }
            if scratch.grey8.len() != width * height {
                return Err(err(&"short plane"));
            }
            LumaView::from_u8(&scratch.grey8, width, height, width).map_err(|e| err(&e))
        }
        _ => Err(err(&"unsupported format")),
    }
}
