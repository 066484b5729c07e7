// SPDX-License-Identifier: MIT OR Apache-2.0
//! The results CSV: header, one row per buffer written as it goes (readable before EOS),
//! switching files while PLAYING, and exactly one warning at the first error (a missing
//! directory, a directory, /dev/full, a /proc file), never one per frame.

mod element_support;

use element_support::*;
use gst::prelude::*;
use gst_video::VideoFormat;

const HEADER: &str =
    "frame,pts_ns,x,y,w,h,confidence,occlusion,state,skipped,track_id,loss_threshold";

#[test]
fn csv_has_one_row_per_buffer_written_as_it_goes() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("track.csv");
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[("results-location", path.to_str().unwrap().to_value())],
    );
    for i in 0..3 {
        r.push_scene(i);
    }
    // no EOS yet: every row is already in the file
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.lines().count(), 4, "{text}");
    r.elem.set_property("init-box", init_box_for(3));
    for i in 3..8 {
        r.push_scene(i);
    }
    // a corrupted buffer: a NaN row saying why
    let mut b = buffer(&r.info, &vec![0u8; (W * H) as usize], 8);
    b.get_mut().unwrap().set_flags(gst::BufferFlags::CORRUPTED);
    r.h.push(b).unwrap();
    r.h.pull().unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], HEADER);
    assert_eq!(lines.len(), 10);
    for (i, l) in lines[1..4].iter().enumerate() {
        assert_eq!(
            *l,
            format!(
                "{},{},NaN,NaN,NaN,NaN,NaN,NaN,idle,,0,NaN",
                i + 1,
                i as u64 * 33_000_000
            )
        );
    }
    let f: Vec<&str> = lines[4].split(',').collect();
    assert_eq!(f[0], "4");
    let (x, y) = target_at(3);
    assert_eq!(
        &f[2..6],
        &[
            format!("{x}.00"),
            format!("{y}.00"),
            "24.00".into(),
            "24.00".into()
        ]
    );
    assert_eq!(&f[8..11], &["tracking", "", "1"]);
    // the threshold a tracked row's confidence is held to, in (0, 1)
    let lt: f64 = f[11].parse().unwrap();
    assert!(lt > 0.0 && lt < 1.0, "{lt}");
    for l in &lines[5..9] {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), 12);
        assert!(f[2].parse::<f64>().unwrap().is_finite());
    }
    // a skipped buffer's row has the box the track was last tracked at
    let last: Vec<&str> = lines[8].split(',').collect();
    let row: Vec<&str> = lines[9].split(',').collect();
    assert_eq!(row[2..6], last[2..6], "{}", lines[9]);
    assert_eq!(row[8..11], ["tracking", "corrupted", "1"], "{}", lines[9]);
    assert!(drain(&r.bus).warnings.is_empty());
}

#[test]
fn changing_results_location_while_playing_starts_the_new_file_at_the_next_buffer() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[
            ("results-location", a.to_str().unwrap().to_value()),
            ("init-box", init_box_for(0).to_value()),
        ],
    );
    for i in 0..3 {
        r.push_scene(i);
    }
    r.elem.set_property("results-location", b.to_str().unwrap());
    assert_eq!(
        r.elem.property::<String>("results-location"),
        b.to_str().unwrap()
    );
    for i in 3..5 {
        r.push_scene(i);
    }
    let ta = std::fs::read_to_string(&a).unwrap();
    let tb = std::fs::read_to_string(&b).unwrap();
    assert_eq!(ta.lines().count(), 4, "{ta}");
    let lb: Vec<&str> = tb.lines().collect();
    assert_eq!(lb.len(), 3, "{tb}");
    assert_eq!(lb[0], HEADER);
    assert!(lb[1].starts_with("4,"), "frame numbers go on: {}", lb[1]);
    // and an empty location stops writing
    r.elem.set_property("results-location", "");
    r.push_scene(5);
    assert_eq!(std::fs::read_to_string(&b).unwrap().lines().count(), 3);
    assert!(drain(&r.bus).warnings.is_empty());
}

#[test]
fn an_unusable_results_path_gives_one_warning_and_tracking_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no/such/dir/out.csv");
    let cases = [
        (missing.to_str().unwrap().to_string(), "cannot create"),
        (dir.path().to_str().unwrap().to_string(), "cannot create"),
        ("/dev/full".to_string(), "cannot write"),
        ("/proc/version".to_string(), "/proc/version"),
    ];
    for (path, says) in cases {
        init();
        let p = gst::parse::launch(&format!(
            "videotestsrc num-buffers=20 pattern=ball ! video/x-raw,format=GRAY8,width=96,height=72 \
             ! sparsetracker post-messages=true init-box=30,20,24,24 particles=60 results-location=\"{path}\" ! fakesink"
        ))
        .unwrap()
        .downcast::<gst::Pipeline>()
        .unwrap();
        let c = run_pipeline(&p);
        assert_eq!(c.warnings.len(), 1, "{path}: {:?}", c.warnings);
        assert!(
            c.warnings[0].contains(&path) && c.warnings[0].contains(says),
            "{path}: {}",
            c.warnings[0]
        );
        assert_eq!(c.frames.len(), 20, "{path}: every buffer passes");
        assert!(
            c.frames.iter().any(|f| f.bbox.is_some()),
            "{path}: tracking goes on"
        );
    }
}
