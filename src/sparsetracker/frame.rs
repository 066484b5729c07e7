// SPDX-License-Identifier: MIT OR Apache-2.0
//! Mapped video frame -> the core's grey [`LumaView`], for every format the element accepts.
//!
//! YUV and GRAY8 frames with a luma plane hand plane 0 over directly (stride kept, no copy);
//! packed 4:2:2 and AYUV frames (capture cards) have their luma gathered into a reusable
//! buffer. GRAY16 samples, and the luma of 10-, 12- and 16-bit YUV (what decoders give for HDR
//! and 10-bit H.265 footage), are byte-swapped as needed and scaled to the full 16-bit range
//! there (see [`to_sixteen_bits`]), and packed RGB is turned into grey there exactly as
//! videoconvert computes Y (see [`RgbLuma`]), so the same picture gives the same grey, and the
//! same boxes, in every format. The formats whose samples are not one per pixel at a fixed
//! place (v210 from SDI cards, 10-bit NV16, planar GBR, 10-bit RGB, ...) are read
//! row by row through GStreamer's own unpacking ([`is_direct`], [`Rows::unpack`]).

use gst::glib;
use gst::glib::translate::{IntoGlib, ToGlibPtr};
use gst_video::prelude::*;
use gst_video::VideoFormat;

use crate::tracking::{ChromaView, LumaData, LumaView};

/// Formats the element accepts, in caps order.
pub const FORMATS: &[VideoFormat] = &[
    VideoFormat::I420,
    VideoFormat::Yv12,
    VideoFormat::Nv12,
    VideoFormat::Nv21,
    VideoFormat::Y42b,
    VideoFormat::Y444,
    VideoFormat::Y41b,
    VideoFormat::A420,
    VideoFormat::Nv16,
    VideoFormat::Nv61,
    VideoFormat::Nv24,
    VideoFormat::Yuy2,
    VideoFormat::Uyvy,
    VideoFormat::Yvyu,
    VideoFormat::Vyuy,
    VideoFormat::Ayuv,
    VideoFormat::Gray8,
    VideoFormat::Gray16Le,
    VideoFormat::Gray16Be,
    VideoFormat::I42010le,
    VideoFormat::I42010be,
    VideoFormat::I42012le,
    VideoFormat::I42012be,
    VideoFormat::I42210le,
    VideoFormat::I42210be,
    VideoFormat::I42212le,
    VideoFormat::I42212be,
    VideoFormat::Y44410le,
    VideoFormat::Y44410be,
    VideoFormat::Y44412le,
    VideoFormat::Y44412be,
    VideoFormat::Y44416le,
    VideoFormat::Y44416be,
    VideoFormat::P01010le,
    VideoFormat::P01010be,
    VideoFormat::P012Le,
    VideoFormat::P012Be,
    VideoFormat::P016Le,
    VideoFormat::P016Be,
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
    // luma plane or packed 8-bit luma, read as above
    VideoFormat::Yuv9,
    VideoFormat::Yvu9,
    VideoFormat::Av12,
    VideoFormat::A42010le,
    VideoFormat::A42010be,
    VideoFormat::A42210le,
    VideoFormat::A42210be,
    VideoFormat::A44410le,
    VideoFormat::A44410be,
    VideoFormat::V308,
    VideoFormat::Iyu2,
    VideoFormat::Vuya,
    // read and drawn through GStreamer's unpack and pack (see `is_direct`)
    VideoFormat::V210,
    VideoFormat::V216,
    VideoFormat::Uyvp,
    VideoFormat::Iyu1,
    VideoFormat::Y210,
    VideoFormat::Y212Le,
    VideoFormat::Y212Be,
    VideoFormat::Y410,
    VideoFormat::Y412Le,
    VideoFormat::Y412Be,
    VideoFormat::Ayuv64,
    VideoFormat::Nv1210le32,
    VideoFormat::Nv1610le32,
    VideoFormat::Nv1210le40,
    VideoFormat::Gbr,
    VideoFormat::Gbr10le,
    VideoFormat::Gbr10be,
    VideoFormat::Gbr12le,
    VideoFormat::Gbr12be,
    VideoFormat::Gbra,
    VideoFormat::Gbra10le,
    VideoFormat::Gbra10be,
    VideoFormat::Gbra12le,
    VideoFormat::Gbra12be,
    VideoFormat::Rgbp,
    VideoFormat::Bgrp,
    VideoFormat::R210,
    VideoFormat::Rgb10a2Le,
    VideoFormat::Bgr10a2Le,
    VideoFormat::Argb64,
    VideoFormat::Argb64Le,
    VideoFormat::Argb64Be,
    VideoFormat::Rgba64Le,
    VideoFormat::Rgba64Be,
    VideoFormat::Bgra64Le,
    VideoFormat::Bgra64Be,
    VideoFormat::Abgr64Le,
    VideoFormat::Abgr64Be,
    VideoFormat::Rgb16,
    VideoFormat::Bgr16,
    VideoFormat::Rgb15,
    VideoFormat::Bgr15,
    VideoFormat::Gray10Le32,
];

/// Whether frames of `finfo` are read (and drawn) in place, one sample per pixel at a fixed
/// byte offset: planar and semi-planar YUV, packed 8-bit YUV, 9- to 16-bit samples in 16-bit
/// words, and packed 8-bit RGB. The others (v210's 10-bit triplets in 32-bit words, the
/// packed NV16_10LE32, planar GBR, 10-bit RGB, AYUV64, ...) go through GStreamer's own
/// unpack and pack functions a row at a time ([`Rows::unpack`], [`Rows::pack`]): those formats
/// have no fixed place per sample, and GStreamer's functions are what videoconvert uses.
pub fn is_direct(finfo: &gst_video::VideoFormatInfo) -> bool {
    let (depth, ps, off0) = (
        finfo.depth()[0],
        finfo.pixel_stride()[0],
        finfo.poffset()[0],
    );
    if finfo.is_complex() || finfo.is_tiled() || ps <= 0 {
        return false;
    }
    if finfo.is_rgb() {
        return finfo.n_planes() == 1 && depth == 8 && (ps == 3 || ps == 4);
    }
    match depth {
        8 => off0 < ps as u32,
        9..=16 => ps == 2 && off0 == 0,
        _ => false,
    }
}

/// The rows of one frame for [`Rows::unpack`] and [`Rows::pack`], GStreamer's unpack and pack
/// functions (the format's own, which videoconvert uses), with their bounds checked first.
/// They are called directly rather than through gstreamer-video's `unpack` and `pack`
/// wrappers, which check every plane against the luma row's offset (so they panic on the
/// lower half of a valid 4:2:0 frame) and only what a fixed pixel stride implies (so for v210
/// and the like, whose pixel stride is 0, a short plane would be read past its end).
/// GStreamer's most planes a frame has (`GST_VIDEO_MAX_PLANES`).
const MAX_PLANES: usize = gst_video::VIDEO_MAX_PLANES;

pub struct Rows<'f> {
    finfo: &'f gst_video::VideoFormatInfo,
    width: u32,
    strides: Vec<i32>,
    /// Bytes a row of each plane needs: its pixels, or for the formats without a pixel
    /// stride the stride GStreamer itself gives a frame of this width.
    need: Vec<i64>,
    /// Rows of the frame per row of each plane, as a power of two (4:2:0 chroma: 1).
    h_sub: Vec<u32>,
    /// Bytes of an unpacked row.
    line: usize,
}

impl<'f> Rows<'f> {
    pub fn new(
        finfo: &'f gst_video::VideoFormatInfo,
        width: u32,
        strides: &[i32],
    ) -> Result<Self, String> {
        let n = finfo.n_planes() as usize;
        let strides = strides.get(..n).ok_or("too few strides")?.to_vec();
        let unpack_ps =
            gst_video::VideoFormatInfo::from_format(finfo.unpack_format()).pixel_stride()[0];
        if unpack_ps <= 0 {
            return Err("no unpack format".into());
        }
        // a row is written in whole chroma groups (v216's odd last pixel takes a pair's
        // 8 bytes), so its pixels are counted to the width rounded up to the subsampling,
        // and so is GStreamer's own stride for the formats without a pixel stride (UYVP's
        // lone last pixel takes a pair's 5 bytes, past the stride of width 1)
        let components = finfo.n_components() as usize;
        let group = 1u32
            << (0..components)
                .map(|c| finfo.w_sub()[c])
                .max()
                .unwrap_or(0)
                .min(4);
        let wide = width.div_ceil(group) * group;
        let packed = gst_video::VideoInfo::builder(finfo.format(), wide.max(1), 2)
            .build()
            .map_err(|e| e.to_string())?;
        let need: Vec<i64> = (0..n)
            .map(|p| {
                let mut bytes = 0i64;
                for c in (0..components).filter(|&c| finfo.plane()[c] as usize == p) {
                    let ps = i64::from(finfo.pixel_stride()[c]);
                    if ps <= 0 {
                        bytes = bytes.max(i64::from(packed.stride()[p]));
                    }
                    bytes = bytes.max(i64::from(finfo.scale_width(c as u8, wide)) * ps);
                }
                bytes
            })
            .collect();
        if let Some(p) = (0..n).find(|&p| i64::from(strides[p]) < need[p]) {
            return Err(format!("stride {} of plane {p} below its row", strides[p]));
        }
        let h_sub = (0..n)
            .map(|p| {
                (0..components)
                    .filter(|&c| finfo.plane()[c] as usize == p)
                    .map(|c| finfo.h_sub()[c])
                    .max()
                    .unwrap_or(0)
                    .min(8)
            })
            .collect();
        let info: *const gst_video::ffi::GstVideoFormatInfo = finfo.to_glib_none().0;
        // SAFETY: a format info is a static table of GStreamer's, valid for the program's life
        let functions = unsafe { (*info).unpack_func.is_some() && (*info).pack_func.is_some() };
        if !functions || finfo.pack_lines() != 1 {
            return Err("no row unpack and pack functions".into());
        }
        Ok(Rows {
            finfo,
            width,
            strides,
            need,
            h_sub,
            line: unpack_ps as usize * width as usize,
        })
    }

    /// Bytes of an unpacked pixel: 4 (AYUV, ARGB) or 8 (AYUV64, ARGB64, 16 bits a component).
    pub fn pixel_bytes(&self) -> usize {
        self.line / (self.width.max(1) as usize)
    }

    /// Every plane holds its row of frame row `y`, and `line` holds an unpacked row.
    fn check(&self, lens: &[usize], y: u32, line: usize) -> Result<(), String> {
        if lens.len() != self.strides.len() {
            return Err(format!(
                "{} planes, {} expected",
                lens.len(),
                self.strides.len()
            ));
        }
        if line < self.line {
            return Err("short line".into());
        }
        for (p, &len) in lens.iter().enumerate() {
            let row = i64::from(y >> self.h_sub[p]);
            if (len as i64) < row * i64::from(self.strides[p]) + self.need[p] {
                return Err(format!(
                    "plane {p} too small for row {y}: {len} < {row} x {} + {}",
                    self.strides[p], self.need[p]
                ));
            }
        }
        Ok(())
    }

    /// Row `y` of `planes`, unpacked into `line` in the format's unpack format (AYUV, AYUV64,
    /// ARGB or ARGB64, native endian).
    pub fn unpack(&self, planes: &[&[u8]], y: u32, line: &mut [u8]) -> Result<(), String> {
        // on the stack, not in a Vec: this runs for every row of a frame
        let n = planes.len();
        let (mut lens, mut src) = ([0usize; MAX_PLANES], [std::ptr::null(); MAX_PLANES]);
        for (p, plane) in planes.iter().take(MAX_PLANES).enumerate() {
            lens[p] = plane.len();
            src[p] = plane.as_ptr().cast::<std::ffi::c_void>();
        }
        self.check(lens.get(..n).ok_or("too many planes")?, y, line.len())?;
        let info: *const gst_video::ffi::GstVideoFormatInfo = self.finfo.to_glib_none().0;
        // SAFETY: `new` checked that the format has an unpack function, `check` that each
        // plane holds the row this one reads (its row for `y` at its stride, `need` bytes
        // long) and that `line` holds `width` unpacked pixels; the planes are as many as the
        // format has, and the strides theirs.
        unsafe {
            if let Some(unpack) = (*info).unpack_func {
                unpack(
                    info,
                    0,
                    line.as_mut_ptr().cast(),
                    src.as_ptr() as *const glib::ffi::gpointer,
                    self.strides.as_ptr(),
                    0,
                    y as i32,
                    self.width as i32,
                );
            }
        }
        Ok(())
    }

    /// [`Rows::unpack`]'s inverse: `line` packed into row `y` of `planes`.
    pub fn pack(
        &self,
        line: &[u8],
        planes: &mut [&mut [u8]],
        site: gst_video::VideoChromaSite,
        y: u32,
    ) -> Result<(), String> {
        let n = planes.len();
        let (mut lens, mut dest) = ([0usize; MAX_PLANES], [std::ptr::null_mut(); MAX_PLANES]);
        for (p, plane) in planes.iter_mut().take(MAX_PLANES).enumerate() {
            lens[p] = plane.len();
            dest[p] = plane.as_mut_ptr().cast::<std::ffi::c_void>();
        }
        self.check(lens.get(..n).ok_or("too many planes")?, y, line.len())?;
        let info: *const gst_video::ffi::GstVideoFormatInfo = self.finfo.to_glib_none().0;
        // SAFETY: as in `unpack`, the other way: `line` holds `width` unpacked pixels, and each
        // plane the row this one writes (`pack_lines` is 1 for every format accepted)
        unsafe {
            if let Some(pack) = (*info).pack_func {
                pack(
                    info,
                    0,
                    line.as_ptr() as glib::ffi::gpointer,
                    line.len() as i32,
                    dest.as_mut_ptr(),
                    self.strides.as_ptr(),
                    site.into_glib(),
                    y as i32,
                    self.width as i32,
                );
            }
        }
        Ok(())
    }
}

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

/// The samples of the last picture given to the tracker, to tell a buffer that repeats it
/// without the GAP flag (a stalled camera sending its last frame again, duplicated frames in a
/// file or a stream). Exact on purpose: a repeat has the same samples, while a "similar"
/// picture may be a target that stands still, which is tracked. Public so that the core's
/// evaluation skips the very frames the element skips.
#[derive(Debug, Default)]
pub struct LastPicture {
    kept: Option<Kept>,
}

#[derive(Debug)]
struct Kept {
    width: usize,
    height: usize,
    samples: KeptSamples,
}

#[derive(Debug)]
enum KeptSamples {
    U8(Vec<u8>),
    U16(Vec<u16>),
}

/// Row `y`'s `width` visible samples of a plane with rows `stride` apart; `None` past the
/// plane's end (which a [`LumaView`] never is).
fn visible_row<T>(d: &[T], y: usize, width: usize, stride: usize) -> Option<&[T]> {
    d.get(y.checked_mul(stride)?..)?.get(..width)
}

fn same_rows<T: PartialEq>(
    kept: &[T],
    d: &[T],
    width: usize,
    height: usize,
    stride: usize,
) -> bool {
    // a row at a time, so two different pictures part at their first different row
    kept.len() == width * height
        && (0..height)
            .all(|y| visible_row(d, y, width, stride) == kept.get(y * width..(y + 1) * width))
}

/// The visible rows of a plane packed into `out`'s allocation; empty for a short plane.
fn packed<T: Copy>(d: &[T], w: usize, h: usize, stride: usize, mut out: Vec<T>) -> Vec<T> {
    if gather_rows(d, w, h, stride, |y| y, &mut out).is_err() {
        out.clear();
    }
    out
}

impl LastPicture {
    /// Forgets the kept picture (a new segment, a reset, a size change): the next one is
    /// never taken for a repeat.
    pub fn clear(&mut self) {
        self.kept = None;
    }

    /// Whether `v` has, sample for sample, the kept picture's visible samples.
    pub fn repeats(&self, v: &LumaView<'_>) -> bool {
        let Some(k) = &self.kept else {
            return false;
        };
        let (w, h, stride) = (v.width(), v.height(), v.stride());
        if (k.width, k.height) != (w, h) {
            return false;
        }
        match (&k.samples, v.data()) {
            (KeptSamples::U8(a), LumaData::U8(d)) => same_rows(a, d, w, h, stride),
            (KeptSamples::U16(a), LumaData::U16(d)) => same_rows(a, d, w, h, stride),
            _ => false,
        }
    }

    /// Keeps `v`'s visible samples, in the allocation of the last picture kept. A plane
    /// shorter than its rows (which a [`LumaView`] never is) keeps nothing a later picture
    /// could repeat.
    pub fn keep(&mut self, v: &LumaView<'_>) {
        let (w, h, stride) = (v.width(), v.height(), v.stride());
        let old = self.kept.take().map(|k| k.samples);
        let samples = match (v.data(), old) {
            (LumaData::U8(d), Some(KeptSamples::U8(o))) => {
                KeptSamples::U8(packed(d, w, h, stride, o))
            }
            (LumaData::U8(d), _) => KeptSamples::U8(packed(d, w, h, stride, Vec::new())),
            (LumaData::U16(d), Some(KeptSamples::U16(o))) => {
                KeptSamples::U16(packed(d, w, h, stride, o))
            }
            (LumaData::U16(d), _) => KeptSamples::U16(packed(d, w, h, stride, Vec::new())),
        };
        self.kept = Some(Kept {
            width: w,
            height: h,
            samples,
        });
    }
}

/// Reusable conversion buffers, kept in the element state so no frame allocates.
#[derive(Debug, Default)]
pub struct Scratch {
    grey8: Vec<u8>,
    grey16: Vec<u16>,
    field8: Vec<u8>,
    field16: Vec<u16>,
    /// One unpacked row, for the formats read through [`Rows::unpack`].
    line: Vec<u8>,
}

/// A grey view of `frame`: borrowed from plane 0 when the format has a luma plane, otherwise
/// converted into `scratch`. An interlaced frame (interleaved caps, or mixed caps with the
/// buffer flagged INTERLACED) gives its top field with the lines doubled ([`top_field`]).
pub fn luma_view<'a>(
    frame: &'a gst_video::VideoFrameRef<&gst::BufferRef>,
    scratch: &'a mut Scratch,
) -> Result<LumaView<'a>, String> {
    let Scratch {
        grey8,
        grey16,
        field8,
        field16,
        line,
    } = scratch;
    let view = frame_luma(frame, grey8, grey16, line)?;
    if !frame.is_interlaced() {
        return Ok(match frame_chroma(frame) {
            Some(c) => view.with_chroma(c).unwrap_or(view),
            None => view,
        });
    }
    top_field(&view, field8, field16).map_err(|e| {
        format!(
            "{:?} {}x{}: {e}",
            frame.format(),
            view.width(),
            view.height()
        )
    })
}

/// The chroma planes of an 8-bit YUV frame whose chroma has planes of its own (I420, YV12,
/// Y42B, Y444, Y41B, A420: planar; NV12, NV21, NV16, NV61, NV24: interleaved Cb/Cr), borrowed;
/// `None` for the other formats (grey, RGB, packed YUV, high bit depths), which the tracker
/// sees in grey. Only the `colour` extension reads them. The evaluation's frame reader takes
/// its chroma from here too, so the core sees the element's pixels.
pub(crate) fn frame_chroma<'a>(
    frame: &'a gst_video::VideoFrameRef<&gst::BufferRef>,
) -> Option<ChromaView<'a>> {
    let fi = frame.format_info();
    if !fi.is_yuv() || fi.n_components() < 3 || fi.depth()[1] != 8 || fi.depth()[2] != 8 {
        return None;
    }
    let (pu, pv) = (fi.plane()[1], fi.plane()[2]);
    let (su, sv) = (fi.pixel_stride()[1], fi.pixel_stride()[2]);
    let strides = frame.plane_stride();
    let (stride_u, stride_v) = (strides[pu as usize], strides[pv as usize]);
    // chroma sharing plane 0 with luma is a packed format
    if pu == 0 || pv == 0 || su != sv || su < 1 || stride_u != stride_v || stride_u < 1 {
        return None;
    }
    let (ou, ov) = (fi.poffset()[1] as usize, fi.poffset()[2] as usize);
    let cb = frame.plane_data(pu).ok()?.get(ou..)?;
    let cr = frame.plane_data(pv).ok()?.get(ov..)?;
    ChromaView::new(
        cb,
        cr,
        frame.comp_width(1) as usize,
        frame.comp_height(1) as usize,
        stride_u as usize,
        su as usize,
        fi.w_sub()[1],
        fi.h_sub()[1],
    )
    .ok()
}

/// The top field of `v` with each of its lines doubled: the picture of one instant, where the
/// woven frame shows a moving target twice, a field apart (combed). The geometry stays the
/// frame's, so no box is converted. Tracking the field beats tracking the woven frame on
/// the shared sequences woven into fields (docs/RESULTS.md, "interlaced caps").
pub fn top_field<'a>(
    v: &LumaView<'_>,
    out8: &'a mut Vec<u8>,
    out16: &'a mut Vec<u16>,
) -> Result<LumaView<'a>, String> {
    let (w, h, stride) = (v.width(), v.height(), v.stride());
    match v.data() {
        LumaData::U8(d) => {
            double_even_rows(d, w, h, stride, out8)?;
            LumaView::from_u8(out8, w, h, w).map_err(|e| e.to_string())
        }
        LumaData::U16(d) => {
            double_even_rows(d, w, h, stride, out16)?;
            LumaView::from_u16(out16, w, h, w).map_err(|e| e.to_string())
        }
    }
}

/// Rows 0, 0, 2, 2, 4, ... of `h` rows of `w` samples, `stride` apart, packed into `out`.
fn double_even_rows<T: Copy>(
    d: &[T],
    w: usize,
    h: usize,
    stride: usize,
    out: &mut Vec<T>,
) -> Result<(), String> {
    gather_rows(d, w, h, stride, |y| y & !1, out)
}

/// `h` rows of `w` samples packed into `out`, row `y` copied from the plane's row
/// `source(y)` (rows `stride` apart). A source row at most `h - 1` starts at most
/// `(h - 1) * stride`, and a view holds `(h - 1) * stride + w` samples, so every row read is
/// inside; checked anyway, as a short row is an error.
fn gather_rows<T: Copy>(
    d: &[T],
    w: usize,
    h: usize,
    stride: usize,
    source: impl Fn(usize) -> usize,
    out: &mut Vec<T>,
) -> Result<(), String> {
    out.clear();
    for y in 0..h {
        let start = source(y) * stride;
        out.extend_from_slice(d.get(start..start + w).ok_or("short row")?);
    }
    Ok(())
}

/// The luma of `frame` as it is: plane 0 borrowed, or converted into `grey8` / `grey16`.
fn frame_luma<'a>(
    frame: &'a gst_video::VideoFrameRef<&gst::BufferRef>,
    grey8: &'a mut Vec<u8>,
    grey16: &'a mut Vec<u16>,
    line: &mut Vec<u8>,
) -> Result<LumaView<'a>, String> {
    let width = frame.width() as usize;
    let height = frame.height() as usize;
    let finfo = frame.format_info();
    let format = frame.format();
    let err = |e: &dyn std::fmt::Display| format!("{format:?} {width}x{height}: {e}");
    let (depth, ps, off0) = (
        finfo.depth()[0],
        finfo.pixel_stride()[0] as usize,
        finfo.poffset()[0] as usize,
    );
    let stride = frame.plane_stride()[0] as usize;
    let data = frame.plane_data(0).map_err(|e| err(&e))?;
    let (w, h) = (width, height);
    if format == VideoFormat::V210 {
        v210_luma(data, stride, w, h, grey16).map_err(|e| err(&e))?;
        return LumaView::from_u16(&grey16[..], w, h, w).map_err(|e| err(&e));
    }
    if !is_direct(&finfo) {
        return unpacked_luma(frame, grey8, grey16, line).map_err(|e| err(&e));
    }
    if finfo.is_rgb() {
        // the pixel as one little-endian word and R, G, B shifted out of it: the same shift
        // for every pixel, so the loop vectorises (indexing the bytes at run-time offsets
        // took 7 ms a 1920x1080 frame); is_direct leaves only 3- and 4-byte pixels here
        let off = finfo.poffset();
        let (rs, gs, bs) = (8 * off[0].min(3), 8 * off[1].min(3), 8 * off[2].min(3));
        let m = RgbLuma::for_height(height);
        let luma = move |v: u32| m.luma((v >> rs) as u8, (v >> gs) as u8, (v >> bs) as u8);
        if ps == 4 {
            gather(data, stride, w, h, ps, grey8, |p| {
                luma(u32::from_le_bytes([p[0], p[1], p[2], p[3]]))
            })
        } else {
            gather(data, stride, w, h, ps, grey8, |p| {
                luma(u32::from_le_bytes([p[0], p[1], p[2], 0]))
            })
        }
        .map_err(|e| err(&e))?;
        return LumaView::from_u8(&grey8[..], w, h, w).map_err(|e| err(&e));
    }
    match depth {
        // 8-bit luma in a plane of its own (planar and semi-planar YUV, GRAY8): borrowed
        8 if ps == 1 && off0 == 0 => LumaView::from_u8(data, w, h, stride).map_err(|e| err(&e)),
        // 8-bit luma interleaved with chroma (YUY2, UYVY, ... from capture cards; AYUV)
        8 if off0 < ps => {
            gather(data, stride, w, h, ps, grey8, |p| p[off0]).map_err(|e| err(&e))?;
            LumaView::from_u8(&grey8[..], w, h, w).map_err(|e| err(&e))
        }
        // GRAY16 and the high-bit-depth YUV formats: one 16-bit word a sample
        9..=16 if ps == 2 && off0 == 0 => {
            let shift = finfo.shift()[0];
            // the byte order chosen once, not per sample (a fifth of a 10-bit 1080p frame's
            // time went to that branch)
            if finfo.is_le() {
                gather(data, stride, w, h, ps, grey16, |b| {
                    to_sixteen_bits(u16::from_le_bytes([b[0], b[1]]), depth, shift)
                })
            } else {
                gather(data, stride, w, h, ps, grey16, |b| {
                    to_sixteen_bits(u16::from_be_bytes([b[0], b[1]]), depth, shift)
                })
            }
            .map_err(|e| err(&e))?;
            LumaView::from_u16(&grey16[..], w, h, w).map_err(|e| err(&e))
        }
        _ => Err(err(&"unsupported format")),
    }
}

/// The luma of a v210 frame (SDI capture cards), scaled to 16 bits as [`Rows::unpack`] scales
/// it: each 16 bytes hold six pixels as four little-endian words of three 10-bit samples, Cb Y
/// Cr, Y Cb Y, Cr Y Cb, Y Cr Y. Written out because unpacking every component to AYUV64 (what
/// GStreamer's function does) to keep one costs milliseconds a 1080p frame (docs/RESULTS.md,
/// "formats read through GStreamer's unpacking").
fn v210_luma(
    data: &[u8],
    stride: usize,
    w: usize,
    h: usize,
    out: &mut Vec<u16>,
) -> Result<(), &'static str> {
    // the six luma samples of a group: (word, bit offset)
    const Y: [(usize, u32); 6] = [(0, 10), (1, 0), (1, 20), (2, 10), (3, 0), (3, 20)];
    let groups = w.div_ceil(6);
    if stride < groups * 16 {
        return Err("stride below a v210 row");
    }
    out.clear();
    out.resize(w * h, 0);
    for (y, dst) in out.chunks_exact_mut(w.max(1)).enumerate() {
        let row = data
            .get(y * stride..y * stride + groups * 16)
            .ok_or("short plane")?;
        // a group of 16 bytes for each 6 pixels (the last group may be partly padding)
        for (d, g) in dst.chunks_mut(6).zip(row.as_chunks::<16>().0) {
            let word =
                |k: usize| u32::from_le_bytes([g[4 * k], g[4 * k + 1], g[4 * k + 2], g[4 * k + 3]]);
            for (o, &(k, shift)) in d.iter_mut().zip(&Y) {
                *o = to_sixteen_bits(((word(k) >> shift) & 0x3ff) as u16, 10, 0);
            }
        }
    }
    Ok(())
}

/// The luma of a frame read through [`Rows::unpack`]: Y of the unpacked AYUV (8-bit) or
/// AYUV64 (16-bit, kept so); for RGB formats the grey of the unpacked ARGB or of ARGB64's
/// top bytes, by [`RgbLuma`] as for packed RGB.
fn unpacked_luma<'a>(
    frame: &gst_video::VideoFrameRef<&gst::BufferRef>,
    grey8: &'a mut Vec<u8>,
    grey16: &'a mut Vec<u16>,
    line: &mut Vec<u8>,
) -> Result<LumaView<'a>, String> {
    let finfo = frame.format_info();
    let (width, height) = (frame.width(), frame.height());
    let (w, h) = (width as usize, height as usize);
    let n = finfo.n_planes();
    let planes = (0..n)
        .map(|p| frame.plane_data(p).map_err(|e| e.to_string()))
        .collect::<Result<Vec<&[u8]>, String>>()?;
    let rows = Rows::new(&finfo, width, frame.plane_stride())?;
    let ps = rows.pixel_bytes();
    let wide = ps == 8;
    line.resize(w * ps, 0);
    let rgb = finfo.is_rgb();
    let m = RgbLuma::for_height(h);
    // component k of pixel x in the unpacked row: a byte, or a native-endian 16-bit word
    let at = |line: &[u8], x: usize, k: usize| -> u16 {
        if wide {
            u16::from_ne_bytes([line[x * 8 + 2 * k], line[x * 8 + 2 * k + 1]])
        } else {
            u16::from(line[x * 4 + k])
        }
    };
    if rgb || !wide {
        grey8.clear();
        grey8.reserve(w * h);
    } else {
        grey16.clear();
        grey16.reserve(w * h);
    }
    for y in 0..height {
        rows.unpack(&planes, y, line)?;
        // x < w and k < 4, so every index is below w * ps = line.len()
        for x in 0..w {
            if rgb {
                let top = |k| {
                    if wide {
                        (at(line, x, k) >> 8) as u8
                    } else {
                        at(line, x, k) as u8
                    }
                };
                grey8.push(m.luma(top(1), top(2), top(3)));
            } else if wide {
                grey16.push(at(line, x, 1));
            } else {
                grey8.push(at(line, x, 1) as u8);
            }
        }
    }
    if rgb || !wide {
        LumaView::from_u8(&grey8[..], w, h, w).map_err(|e| e.to_string())
    } else {
        LumaView::from_u16(&grey16[..], w, h, w).map_err(|e| e.to_string())
    }
}

/// One sample per pixel of a plane into `out`, rows packed: `h` rows `stride` bytes apart, each
/// `w` pixels of `ps` bytes, `sample` reading a pixel's bytes (a slice of exactly `ps`).
fn gather<T: Copy + Default>(
    data: &[u8],
    stride: usize,
    w: usize,
    h: usize,
    ps: usize,
    out: &mut Vec<T>,
    sample: impl Fn(&[u8]) -> T,
) -> Result<(), &'static str> {
    // the pixel stride as a constant, so that the per-pixel loop is unrolled and vectorised
    // (with it read at run time, packed RGB's luma took 7 ms a 1920x1080 frame)
    match ps {
        2 => gather_n::<2, T>(data, stride, w, h, out, sample),
        3 => gather_n::<3, T>(data, stride, w, h, out, sample),
        4 => gather_n::<4, T>(data, stride, w, h, out, sample),
        _ => Err("unsupported pixel stride"),
    }
}

fn gather_n<const PS: usize, T: Copy + Default>(
    data: &[u8],
    stride: usize,
    w: usize,
    h: usize,
    out: &mut Vec<T>,
    sample: impl Fn(&[u8]) -> T,
) -> Result<(), &'static str> {
    if stride == 0 || w == 0 {
        return Err("no stride");
    }
    out.clear();
    out.resize(w * h, T::default());
    let mut rows = data.chunks(stride);
    // written through a slice rather than pushed, so the compiler knows the output does not
    // alias what the sampler reads and keeps its coefficients in registers
    for dst in out.chunks_exact_mut(w) {
        let row = rows.next().ok_or("short plane")?;
        let (pixels, _) = row.get(..w * PS).ok_or("short row")?.as_chunks::<PS>();
        for (o, p) in dst.iter_mut().zip(pixels) {
            *o = sample(p);
        }
    }
    Ok(())
}

/// A `depth`-bit sample stored `shift` bits up in a 16-bit word (P010: 10 bits, 6 up; I420_10:
/// 10 bits, 0 up), scaled to 16 bits by repeating its top bits below it, so that full scale
/// stays full scale (1023 -> 65535) as GRAY16's 16 bits do. Bits outside the sample (invalid
/// data) are ignored. `depth` is 8 to 16 (clamped).
#[inline]
pub fn to_sixteen_bits(word: u16, depth: u32, shift: u32) -> u16 {
    let depth = depth.clamp(8, 16);
    let v = (u32::from(word) >> shift.min(15)) & ((1u32 << depth) - 1);
    // v < 2^depth, so both parts fit in 16 bits; at depth 16 it is v itself
    ((v << (16 - depth)) | (v >> (2 * depth - 16))) as u16
}

/// The element's always pads, both with every format of [`FORMATS`].
pub(super) fn pad_templates() -> Vec<gst::PadTemplate> {
    let caps = gst_video::VideoCapsBuilder::new()
        .format_list(FORMATS.iter().copied())
        .build();
    [
        ("src", gst::PadDirection::Src),
        ("sink", gst::PadDirection::Sink),
    ]
    .into_iter()
    .map(|(name, dir)| {
        gst::PadTemplate::new(name, dir, gst::PadPresence::Always, &caps)
            .expect("valid pad template")
    })
    .collect()
}

#[cfg(test)]
mod tests {
    use super::{is_direct, to_sixteen_bits, top_field, LastPicture, RgbLuma, Rows, FORMATS};
    use crate::tracking::{LumaData, LumaView};

    #[test]
    fn a_repeat_is_the_same_visible_samples_whatever_the_padding() {
        // 5x3 samples in rows 8 apart, and the same picture packed with other padding
        let mut padded = vec![7u8; 8 * 3];
        let packed: Vec<u8> = (0..15).map(|i| i as u8 * 3).collect();
        for y in 0..3 {
            padded[y * 8..y * 8 + 5].copy_from_slice(&packed[y * 5..y * 5 + 5]);
        }
        let a = LumaView::from_u8(&padded, 5, 3, 8).unwrap();
        let b = LumaView::from_u8(&packed, 5, 3, 5).unwrap();
        let mut last = LastPicture::default();
        assert!(!last.repeats(&a), "nothing kept yet");
        last.keep(&a);
        assert!(last.repeats(&a) && last.repeats(&b));
        // the padding is not the picture
        padded[6] = 99;
        assert!(last.repeats(&LumaView::from_u8(&padded, 5, 3, 8).unwrap()));
        // one sample in the last row, another size, another depth: not a repeat
        let mut other = packed.clone();
        other[14] ^= 1;
        assert!(!last.repeats(&LumaView::from_u8(&other, 5, 3, 5).unwrap()));
        assert!(!last.repeats(&LumaView::from_u8(&packed, 5, 2, 5).unwrap()));
        assert!(!last.repeats(&LumaView::from_u8(&packed, 3, 5, 3).unwrap()));
        let wide: Vec<u16> = packed.iter().map(|&v| v as u16).collect();
        let c = LumaView::from_u16(&wide, 5, 3, 5).unwrap();
        assert!(!last.repeats(&c));
        // a 16-bit picture kept in its place, then forgotten
        last.keep(&c);
        assert!(last.repeats(&c) && !last.repeats(&b));
        last.clear();
        assert!(!last.repeats(&c));
    }

    mod repeats {
        use super::{LastPicture, LumaView};
        use proptest::prelude::*;

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(500))]
            /// Any picture, with any padding, repeats itself; changing any one visible sample
            /// makes it another picture, changing its padding does not.
            #[test]
            fn one_changed_sample_is_another_picture(
                w in 1usize..40,
                h in 1usize..12,
                pad in 0usize..9,
                seed in any::<u64>(),
                at in any::<prop::sample::Index>(),
            ) {
                let stride = w + pad;
                let data: Vec<u8> = (0..stride * h)
                    .map(|i| (seed.wrapping_mul(i as u64 + 1) >> 13) as u8)
                    .collect();
                let v = LumaView::from_u8(&data, w, h, stride).unwrap();
                let mut last = LastPicture::default();
                last.keep(&v);
                prop_assert!(last.repeats(&v));
                let i = at.index(w * h);
                let mut changed = data.clone();
                changed[(i / w) * stride + i % w] ^= 0x10;
                prop_assert!(!last.repeats(&LumaView::from_u8(&changed, w, h, stride).unwrap()));
                // a change in the padding is the same picture
                if pad > 0 {
                    let mut p = data.clone();
                    p[(i / w) * stride + w] ^= 0x10;
                    prop_assert!(last.repeats(&LumaView::from_u8(&p, w, h, stride).unwrap()));
                }
            }
        }
    }

    #[test]
    fn a_plane_too_small_for_the_row_is_an_error_not_a_panic() {
        gst::init().unwrap();
        let finfo = gst_video::VideoFormatInfo::from_format(gst_video::VideoFormat::V210);
        assert!(!is_direct(&finfo));
        // 12 pixels of v210: two 16-byte groups a row, rows 128 bytes apart
        let plane = vec![0u8; 128 * 3];
        let mut line = vec![0u8; 12 * 8];
        let rows = Rows::new(&finfo, 12, &[128]).unwrap();
        assert!(rows.unpack(&[&plane], 2, &mut line).is_ok());
        assert!(rows.unpack(&[&plane], 3, &mut line).is_err());
        assert!(rows
            .unpack(&[&plane[..128 * 2 + 20]], 2, &mut line)
            .is_err());
        assert!(rows.unpack(&[&plane, &plane], 0, &mut line).is_err());
        assert!(rows.unpack(&[&plane], 0, &mut line[..8]).is_err());
        // a stride below v210's 128-byte row
        assert!(Rows::new(&finfo, 12, &[32]).is_err());
    }

    /// `len` pseudo-random bytes (xorshift32 from `seed`).
    fn noise(seed: u32, len: usize) -> Vec<u8> {
        let mut state = seed | 1;
        (0..len)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                state as u8
            })
            .collect()
    }

    mod rows {
        use super::super::{is_direct, Rows, FORMATS};
        use proptest::prelude::*;

        fn unpacked_formats() -> Vec<gst_video::VideoFormat> {
            gst::init().unwrap();
            FORMATS
                .iter()
                .copied()
                .filter(|&f| !is_direct(&gst_video::VideoFormatInfo::from_format(f)))
                .collect()
        }

        /// GStreamer's pack writes whole groups of pixels (v216: pairs, v210: six), past
        /// what a plane's pixel stride says: `Rows` refuses a plane too short for them rather
        /// than let the function write past its end. Every unpacked format, widths 1-79,
        /// padded or not: each row is unpacked and packed into planes followed by guard
        /// bytes, which must stay untouched; a refusal is allowed only where the plane is
        /// shorter than its rows' groups (never for widths a multiple of 12 without padding).
        #[test]
        fn pack_never_writes_past_a_plane() {
            for format in unpacked_formats() {
                for w in 1u32..80 {
                    for (h, pad) in [(1u32, 0u32), (2, 3), (3, 17), (5, 0)] {
                        let mut info = gst_video::VideoInfo::builder(format, w, h).build().unwrap();
                        let mut align = gst_video::VideoAlignment::new(
                            0,
                            0,
                            pad,
                            0,
                            &[0; gst_video::VIDEO_MAX_PLANES],
                        );
                        info.align(&mut align).unwrap();
                        let finfo = info.format_info();
                        let n = finfo.n_planes() as usize;
                        let off = info.offset()[..n].to_vec();
                        let wide = gst_video::VideoFormatInfo::from_format(finfo.unpack_format())
                            .depth()[0]
                            > 8;
                        let ps = if wide { 8 } else { 4 };
                        let line_len = w as usize * ps;
                        let mut line = vec![0u8; line_len + 64];
                        let lens: Vec<usize> = (0..n)
                            .map(|p| off.get(p + 1).copied().unwrap_or(info.size()) - off[p])
                            .collect();
                        let mut planes: Vec<Vec<u8>> = lens
                            .iter()
                            .map(|&l| [vec![0u8; l], vec![0xAA; 512]].concat())
                            .collect();
                        let must = pad == 0 && w % 12 == 0;
                        let Ok(rows) = Rows::new(&finfo, w, info.stride()) else {
                            assert!(!must, "{format:?} {w}x{h} refused");
                            continue;
                        };
                        for y in 0..h {
                            let refs: Vec<&[u8]> =
                                planes.iter().zip(&lens).map(|(p, &l)| &p[..l]).collect();
                            let read = rows.unpack(&refs, y, &mut line[..line_len]);
                            assert!(read.is_ok() || !must, "{format:?} {w}x{h}: {read:?}");
                            assert!(
                                line[line_len..].iter().all(|&b| b == 0),
                                "{format:?} {w}x{h}"
                            );
                            let mut muts: Vec<&mut [u8]> = planes
                                .iter_mut()
                                .zip(&lens)
                                .map(|(p, &l)| &mut p[..l])
                                .collect();
                            let site = info.chroma_site();
                            let written = rows.pack(&line[..line_len], &mut muts, site, y);
                            assert!(written.is_ok() || !must, "{format:?} {w}x{h}: {written:?}");
                            for (p, plane) in planes.iter().enumerate() {
                                assert!(
                                    plane[lens[p]..].iter().all(|&b| b == 0xAA),
                                    "{format:?} {w}x{h} pad {pad} row {y}: written past plane {p}"
                                );
                            }
                        }
                    }
                }
            }
        }

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(600))]

            /// A frame GStreamer lays out (any size, padded rows) unpacks on every row, and
            /// what is unpacked survives a pack and a second unpack; a plane cut short is an
            /// error on the rows it no longer holds, never a read past its end.
            #[test]
            fn rows_round_trip_and_refuse_short_planes(
                pick in 0usize..1000,
                w in 1u32..80,
                h in 1u32..12,
                pad in 0u32..40,
                seed in any::<u32>(),
                cut in 0usize..100,
            ) {
                let formats = unpacked_formats();
                let format = formats[pick % formats.len()];
                let mut info = gst_video::VideoInfo::builder(format, w, h).build().unwrap();
                let mut align =
                    gst_video::VideoAlignment::new(0, 0, pad, 0, &[0; gst_video::VIDEO_MAX_PLANES]);
                info.align(&mut align).unwrap();
                let finfo = info.format_info();
                let n = finfo.n_planes() as usize;
                let mut data = super::noise(seed, info.size());
                let off = info.offset()[..n].to_vec();
                let Ok(rows) = Rows::new(&finfo, w, info.stride()) else {
                    prop_assert!(pad > 0 || w % 12 != 0, "{:?} {}x{} refused", format, w, h);
                    return Ok(());
                };
                let ps = if gst_video::VideoFormatInfo::from_format(finfo.unpack_format()).depth()[0] > 8 { 8 } else { 4 };
                let (mut a, mut b) = (vec![0u8; w as usize * ps], vec![0u8; w as usize * ps]);
                let planes_of = |d: &[u8]| -> Vec<Vec<u8>> {
                    (0..n)
                        .map(|p| d[off[p]..off.get(p + 1).copied().unwrap_or(d.len())].to_vec())
                        .collect()
                };
                for y in 0..h {
                    let planes = planes_of(&data);
                    let refs: Vec<&[u8]> = planes.iter().map(|p| p.as_slice()).collect();
                    // GStreamer lays out some frames shorter than its pack writes (a lone
                    // last pixel of a pair): those may be refused, the others must be read
                    if rows.unpack(&refs, y, &mut a).is_err() {
                        prop_assert!(pad > 0 || w % 12 != 0, "{format:?} row {y}");
                        return Ok(());
                    }
                    let mut planes = planes_of(&data);
                    {
                        let mut muts: Vec<&mut [u8]> = planes.iter_mut().map(|p| p.as_mut_slice()).collect();
                        let site = info.chroma_site();
                        prop_assert!(rows.pack(&a, &mut muts, site, y).is_ok());
                    }
                    let refs: Vec<&[u8]> = planes.iter().map(|p| p.as_slice()).collect();
                    prop_assert!(rows.unpack(&refs, y, &mut b).is_ok());
                    // luma (or R, G, B) in its `depth` bits (the bits below them are not
                    // the sample's, and Y210's unpacking passes them through); chroma of
                    // 4:2:0 odd rows is not written back
                    let comps = if finfo.is_rgb() { 1..4 } else { 1..2 };
                    let depth = finfo.depth()[0].clamp(1, 16);
                    let value = |v: &[u8], x: usize, c: usize| -> u16 {
                        if ps == 8 {
                            let o = x * 8 + 2 * c;
                            u16::from_ne_bytes([v[o], v[o + 1]]) >> (16 - depth)
                        } else {
                            u16::from(v[x * 4 + c])
                        }
                    };
                    for x in 0..w as usize {
                        for c in comps.clone() {
                            prop_assert_eq!(
                                value(&a, x, c), value(&b, x, c),
                                "{:?} {}x{} row {} pixel {} component {}", format, w, h, y, x, c
                            );
                        }
                    }
                    for (p, plane) in planes.iter().enumerate() {
                        data[off[p]..off[p] + plane.len()].copy_from_slice(plane);
                    }
                }
                // the last plane cut short: its last rows are refused
                let mut planes = planes_of(&data);
                let last = planes.len() - 1;
                // the plane ends before the last row's bytes do (GStreamer may lay out more
                // rows than the frame has: GRAY10_LE32's height is rounded up to even)
                let row = ((h - 1) >> rows.h_sub[last]) as usize * info.stride()[last] as usize;
                let keep = (row + rows.need[last] as usize).saturating_sub(1 + cut);
                planes[last].truncate(keep);
                let refs: Vec<&[u8]> = planes.iter().map(|p| p.as_slice()).collect();
                prop_assert!(rows.unpack(&refs, h - 1, &mut a).is_err(), "{:?} {}x{}", format, w, h);
            }
        }
    }

    #[test]
    fn the_last_row_of_a_four_two_zero_frame_is_unpacked() {
        // gstreamer-video's own wrapper panics here: it checks the chroma plane, half as
        // high, against the luma row's offset
        gst::init().unwrap();
        let info = gst_video::VideoInfo::builder(gst_video::VideoFormat::Nv1210le32, 12, 4)
            .build()
            .unwrap();
        let finfo = info.format_info();
        let (s, o) = (info.stride(), info.offset());
        let data = vec![0u8; info.size()];
        let (luma, chroma) = data.split_at(o[1]);
        let rows = Rows::new(&finfo, 12, s).unwrap();
        let mut line = vec![0u8; 12 * 8];
        for y in 0..4 {
            assert!(
                rows.unpack(&[luma, chroma], y, &mut line).is_ok(),
                "row {y}"
            );
        }
        // one chroma row short: rows 2 and 3 read it
        let short = &chroma[..s[1] as usize];
        assert!(rows.unpack(&[luma, short], 1, &mut line).is_ok());
        assert!(rows.unpack(&[luma, short], 2, &mut line).is_err());
        let mut out = vec![0u8; info.size()];
        let (l, c) = out.split_at_mut(o[1]);
        let site = gst_video::VideoChromaSite::empty();
        assert!(rows.pack(&line, &mut [l, c], site, 3).is_ok());
    }

    #[test]
    fn v210_luma_is_the_luma_gstreamer_unpacks() {
        gst::init().unwrap();
        let finfo = gst_video::VideoFormatInfo::from_format(gst_video::VideoFormat::V210);
        // widths that end inside a group, rows 128 bytes apart, pseudo-random words
        for w in [1usize, 5, 6, 7, 13, 47, 48] {
            let stride = w.div_ceil(48) * 128;
            let h = 3;
            let plane = noise(0x1234_5678 ^ w as u32, stride * h);
            let mut out = Vec::new();
            super::v210_luma(&plane, stride, w, h, &mut out).unwrap();
            let rows = Rows::new(&finfo, w as u32, &[stride as i32]).unwrap();
            let mut line = vec![0u8; w * 8];
            for y in 0..h {
                rows.unpack(&[&plane], y as u32, &mut line).unwrap();
                let expected: Vec<u16> = (0..w)
                    .map(|x| u16::from_ne_bytes([line[x * 8 + 2], line[x * 8 + 3]]))
                    .collect();
                assert_eq!(&out[y * w..(y + 1) * w], &expected[..], "width {w} row {y}");
            }
        }
        let mut out = Vec::new();
        assert!(super::v210_luma(&[0; 10], 128, 6, 1, &mut out).is_err());
        assert!(super::v210_luma(&[0; 256], 16, 12, 1, &mut out).is_err());
    }

    #[test]
    fn the_formats_read_in_place_are_those_of_the_direct_paths() {
        gst::init().unwrap();
        let direct = |f| is_direct(&gst_video::VideoFormatInfo::from_format(f));
        use gst_video::VideoFormat as F;
        for f in [
            F::I420,
            F::Nv12,
            F::Yuy2,
            F::Uyvy,
            F::Ayuv,
            F::Gray16Le,
            F::P01010le,
            F::Bgrx,
        ] {
            assert!(direct(f), "{f:?}");
        }
        for f in [
            F::V210,
            F::Y210,
            F::Y410,
            F::Gbr,
            F::R210,
            F::Argb64,
            F::Iyu1,
            F::V216,
        ] {
            assert!(!direct(f), "{f:?}");
        }
        // every format is either read in place or has an unpack format
        for &f in FORMATS {
            let finfo = gst_video::VideoFormatInfo::from_format(f);
            assert!(direct(f) || finfo.unpack_format() != F::Unknown, "{f:?}");
        }
    }

    #[test]
    fn the_top_field_doubles_the_even_lines_of_any_stride() {
        // 3 samples a row, 5 rows, rows 4 apart; the padding is never read
        let d8: Vec<u8> = (0..20).map(|i| if i % 4 == 3 { 99 } else { i }).collect();
        let d16: Vec<u16> = d8.iter().map(|&v| u16::from(v) * 1000).collect();
        let (mut o8, mut o16) = (Vec::new(), Vec::new());
        let v8 = LumaView::from_u8(&d8, 3, 5, 4).unwrap();
        let f = top_field(&v8, &mut o8, &mut o16).unwrap();
        assert_eq!((f.width(), f.height(), f.stride()), (3, 5, 3));
        let rows = [0, 0, 2, 2, 4];
        let expected: Vec<u8> = rows
            .iter()
            .flat_map(|&r| (0..3).map(move |x| r * 4 + x))
            .collect();
        assert!(matches!(f.data(), LumaData::U8(d) if d == expected.as_slice()));
        let v16 = LumaView::from_u16(&d16, 3, 5, 4).unwrap();
        let (mut o8, mut o16) = (Vec::new(), Vec::new());
        let f = top_field(&v16, &mut o8, &mut o16).unwrap();
        let expected: Vec<u16> = expected.iter().map(|&v| u16::from(v) * 1000).collect();
        assert!(matches!(f.data(), LumaData::U16(d) if d == expected.as_slice()));
    }

    #[test]
    fn samples_are_scaled_to_sixteen_bits_with_full_scale_kept() {
        assert_eq!(to_sixteen_bits(0xabcd, 16, 0), 0xabcd);
        // I420_10LE: 10 bits at the bottom
        assert_eq!(to_sixteen_bits(1023, 10, 0), 65535);
        assert_eq!(to_sixteen_bits(0, 10, 0), 0);
        assert_eq!(to_sixteen_bits(512, 10, 0), 0x8020);
        // P010: 10 bits at the top, the bottom six ignored
        assert_eq!(to_sixteen_bits(1023 << 6 | 0x3f, 10, 6), 65535);
        assert_eq!(to_sixteen_bits(512 << 6, 10, 6), 0x8020);
        // 12 bits: the top four repeated below
        assert_eq!(to_sixteen_bits(0xfff, 12, 0), 65535);
        assert_eq!(to_sixteen_bits(0x800, 12, 0), 0x8008);
        // garbage above a low-aligned sample is ignored
        assert_eq!(
            to_sixteen_bits(0xfc00 | 5, 10, 0),
            to_sixteen_bits(5, 10, 0)
        );
        // every 10-bit value: monotone, and within one 10-bit step of v * 65535 / 1023
        let mut last = 0;
        for v in 0..1024u16 {
            let s = to_sixteen_bits(v, 10, 0);
            assert!(s >= last);
            last = s;
            let exact = f64::from(v) * 65535.0 / 1023.0;
            assert!((f64::from(s) - exact).abs() < 64.0, "{v}: {s} vs {exact}");
        }
    }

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
