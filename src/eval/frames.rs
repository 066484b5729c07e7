// SPDX-License-Identifier: MIT OR Apache-2.0
//! An OTB sequence's JPEG frames decoded to the luma plane the element tracks on, by
//! GStreamer's own decoder: the core tests, benches and tools (`track_core`, `detector`,
//! `evaluate --profile`) then see the pixels the element sees in the evaluate pipeline, so a
//! core run's boxes equal the pipeline's.

use std::path::{Path, PathBuf};

use gst_video::prelude::*;

use crate::tracking::image::{ChromaView, LumaView};

/// An owned 8-bit frame: its luma, rows packed (stride = width), and the decoder's chroma
/// planes when it gave colour.
pub struct GreyFrame {
    /// `width * height` samples, row after row.
    pub data: Vec<u8>,
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// The Cb and Cr planes (grey JPEGs have none).
    pub chroma: Option<FrameChroma>,
}

/// Owned planar chroma, rows packed.
pub struct FrameChroma {
    /// Cb samples, `width * height`.
    pub cb: Vec<u8>,
    /// Cr samples, `width * height`.
    pub cr: Vec<u8>,
    /// Chroma samples per row.
    pub width: usize,
    /// Chroma rows.
    pub height: usize,
    /// Log2 horizontal subsampling.
    pub sub_x: u32,
    /// Log2 vertical subsampling.
    pub sub_y: u32,
}

impl GreyFrame {
    /// The frame as the tracker's borrowed planes, with chroma when it has some (the element
    /// reads the same planes of the decoder's buffer).
    pub fn view(&self) -> LumaView<'_> {
        let luma = LumaView::from_u8(&self.data, self.width, self.height, self.width)
            .expect("packed frame");
        match &self.chroma {
            Some(c) => ChromaView::new(
                &c.cb, &c.cr, c.width, c.height, c.width, 1, c.sub_x, c.sub_y,
            )
            .and_then(|cv| luma.with_chroma(cv))
            .expect("packed chroma covering the frame"),
            None => luma,
        }
    }
}

/// Copies `h` rows of `w` samples of a plane `stride` bytes apart, or `None` if it is short.
fn packed(plane: &[u8], stride: usize, w: usize, h: usize) -> Option<Vec<u8>> {
    let mut data = Vec::with_capacity(w * h);
    for row in plane.chunks(stride.max(1)).take(h) {
        data.extend_from_slice(row.get(..w)?);
    }
    (data.len() == w * h).then_some(data)
}

/// `(components, max horizontal, max vertical sampling factor)` from a JPEG's SOF marker.
pub fn jpeg_layout(path: &Path) -> Option<(u8, u8, u8)> {
    let d = std::fs::read(path).ok()?;
    let mut i = 2;
    while i + 9 < d.len() && d[i] == 0xff {
        let marker = d[i + 1];
        let len = usize::from(d[i + 2]) << 8 | usize::from(d[i + 3]);
        if matches!(marker, 0xc0..=0xc3 | 0xc5..=0xc7 | 0xc9..=0xcb | 0xcd..=0xcf) {
            let n = d[i + 9];
            let (mut h, mut v) = (1, 1);
            for k in 0..usize::from(n) {
                let f = *d.get(i + 11 + 3 * k)?;
                h = h.max(f >> 4);
                v = v.max(f & 15);
            }
            return Some((n, h, v));
        }
        i += 2 + len;
    }
    None
}

/// The JPEG decoder for a sequence: `jpegdec`, except for single-component (grey) JPEGs with
/// a sampling factor above 1, which GStreamer 1.22's jpegdec cannot decode ("Buffer passed
/// to JPEG library is too small", every frame dropped; OTB Car4 is such a sequence): those
/// go through `avdec_mjpeg` (gstreamer1.0-libav).
pub fn choose_decoder(first_frame: &Path, forced: Option<&str>) -> Result<String, String> {
    if let Some(f) = forced {
        return Ok(f.to_string());
    }
    let grey_subsampled = matches!(jpeg_layout(first_frame), Some((1, h, v)) if h > 1 || v > 1);
    if !grey_subsampled {
        return Ok("jpegdec".into());
    }
    if gst::ElementFactory::find("avdec_mjpeg").is_some() {
        Ok("avdec_mjpeg".into())
    } else {
        Err(format!(
            "{}: grey JPEG with subsampled luma, which jpegdec (GStreamer 1.22) cannot decode; \
             install gstreamer1.0-libav (avdec_mjpeg) or pass --decoder",
            first_frame.display()
        ))
    }
}

/// Decodes the frames with GStreamer itself, `appsrc (image/jpeg, parsed) ! DECODER ! appsink`
/// with the decoder of [`choose_decoder`] (the evaluate tool's pipeline up to the tracker),
/// and keeps plane 0, the luma the element tracks on. So the core tests, benches and
/// `track_core` see exactly the pixels the element sees in a pipeline. Panics when a frame
/// does not decode (see [`try_load_grey`]).
pub fn load_grey(paths: &[PathBuf]) -> Vec<GreyFrame> {
    try_load_grey(paths).unwrap_or_else(|e| panic!("decoding frames: {e}"))
}

/// The source of a pipeline fed one whole JPEG file per buffer at `fps`/1, timed: its caps
/// say `parsed` so that jpegdec does not parse again (its own parser trips on some files,
/// e.g. OTB Car4: "Buffer passed to JPEG library is too small").
pub fn jpeg_source(fps: i32) -> gst_app::AppSrc {
    let caps = gst::Caps::builder("image/jpeg")
        .field("parsed", true)
        .field("framerate", gst::Fraction::new(fps, 1))
        .build();
    gst_app::AppSrc::builder()
        .caps(&caps)
        .format(gst::Format::Time)
        .block(true)
        .max_buffers(4)
        .build()
}

/// The chroma of the decoder's frame as the element reads it (`frame::frame_chroma`: 8-bit
/// planar and semi-planar YUV), copied; `None` for grey or other layouts.
fn frame_chroma(frame: &gst_video::VideoFrameRef<&gst::BufferRef>) -> Option<FrameChroma> {
    let c = crate::sparsetracker::frame::frame_chroma(frame)?;
    let (cb, cr) = c.packed();
    Some(FrameChroma {
        cb,
        cr,
        width: c.width(),
        height: c.height(),
        sub_x: c.sub_x(),
        sub_y: c.sub_y(),
    })
}

/// [`load_grey`], with the reason instead of a panic when a frame does not decode: no
/// decoder, a decoding error, fewer frames than files, or a decoder giving something other
/// than 8-bit luma.
pub fn try_load_grey(paths: &[PathBuf]) -> Result<Vec<GreyFrame>, String> {
    let Some(first) = paths.first() else {
        return Ok(Vec::new());
    };
    gst::init().map_err(|e| e.to_string())?;
    let decoder = choose_decoder(first, None)?;
    let pipeline = gst::Pipeline::new();
    let src = jpeg_source(30);
    let dec = gst::ElementFactory::make(&decoder)
        .build()
        .map_err(|_| format!("no {decoder} element"))?;
    let sink = gst_app::AppSink::builder().sync(false).build();
    pipeline
        .add_many([src.upcast_ref(), &dec, sink.upcast_ref()])
        .map_err(|e| e.to_string())?;
    gst::Element::link_many([src.upcast_ref(), &dec, sink.upcast_ref()])
        .map_err(|e| e.to_string())?;
    pipeline
        .set_state(gst::State::Playing)
        .map_err(|e| e.to_string())?;
    let files = paths.to_vec();
    let feeder = std::thread::spawn(move || -> Result<(), String> {
        let dur = gst::ClockTime::SECOND / 30;
        for (i, f) in files.iter().enumerate() {
            let data = std::fs::read(f).map_err(|e| format!("{}: {e}", f.display()))?;
            let mut buf = gst::Buffer::from_mut_slice(data);
            {
                let b = buf.get_mut().expect("new buffer is writable");
                b.set_pts(dur * i as u64);
                b.set_duration(dur);
            }
            if src.push_buffer(buf).is_err() {
                return Ok(());
            }
        }
        let _ = src.end_of_stream();
        Ok(())
    });
    let mut out = Vec::with_capacity(paths.len());
    let result = (|| -> Result<(), String> {
        while out.len() < paths.len() {
            let sample = sink.pull_sample().map_err(|_| {
                let bus = pipeline.bus().expect("bus");
                match bus.pop_filtered(&[gst::MessageType::Error]) {
                    Some(m) => format!("{m:?}"),
                    None => format!("stream ended after {} of {} frames", out.len(), paths.len()),
                }
            })?;
            let caps = sample.caps().ok_or("sample without caps")?;
            let info = gst_video::VideoInfo::from_caps(caps).map_err(|e| e.to_string())?;
            if !(info.format_info().is_yuv() || info.format_info().is_gray())
                || info.format_info().depth()[0] != 8
            {
                return Err(format!("decoder gave {:?}, not 8-bit luma", info.format()));
            }
            let buffer = sample.buffer().ok_or("sample without buffer")?;
            let frame = gst_video::VideoFrameRef::from_buffer_ref_readable(buffer, &info)
                .map_err(|e| e.to_string())?;
            let (w, h) = (info.width() as usize, info.height() as usize);
            let stride = frame.plane_stride()[0] as usize;
            let plane = frame.plane_data(0).map_err(|e| e.to_string())?;
            let data = packed(plane, stride, w, h).ok_or("short plane")?;
            out.push(GreyFrame {
                data,
                width: w,
                height: h,
                chroma: frame_chroma(&frame),
            });
        }
        Ok(())
    })();
    let _ = pipeline.set_state(gst::State::Null);
    feeder.join().map_err(|_| "feeder panicked")??;
    result.map(|()| out)
}
