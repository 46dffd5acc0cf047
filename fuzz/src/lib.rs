//! The bodies of garvey's fuzz targets, as plain functions over bytes, so that the same
//! code runs under cargo-fuzz (nightly, libFuzzer, sanitizers: `fuzz/fuzz_targets/`) and
//! under stable in CI (`tests/fuzz_corpus.rs` includes this file as a module and runs the
//! committed corpus and seeded mutations of it through every body).
//!
//! A body panics when garvey misbehaves on its input: a panic inside garvey, a broken
//! round trip, a result that breaks its own invariants, or (with [`CapAlloc`] as the
//! global allocator) an allocation larger than [`ALLOC_LIMIT`]. Errors are the expected
//! answer to bad input and are only rendered, never asserted on.

use garvey_core::mission::Mission;
use garvey_core::plugin::PluginRegistry;
use garvey_core::taxonomy::Taxonomy;
use garvey_dataset::{Calib, FrameMeta};
use garvey_dataset::{depth, label};
use garvey_onnx::ModelSidecar;
use garvey_record::reader::read_messages_from_bytes;
use garvey_ros_msgs::cdr;
use garvey_ros_msgs::image::{decode_depth, decode_rgb, intrinsics};
use garvey_ros_msgs::msgs::{CameraInfo, Image};
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

/// No single allocation may ask for more than this (the MCAP reader's record and chunk
/// limits are 256 MiB too).
pub const ALLOC_LIMIT: usize = 256 << 20;

/// The fuzz targets, by their cargo-fuzz names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// garvey-record's MCAP reader over bytes; CDR messages go on to [`cdr_image`].
    McapReader,
    /// A CDR payload as sensor_msgs Image (RGB and depth decoding) and CameraInfo.
    CdrImage,
    /// A mission file: parsing, then validation against the embedded taxonomy.
    MissionToml,
    /// A model sidecar (`model.toml`): parsing and its own TOML read back.
    ModelSidecar,
    /// SUN RGB-D label, calib, depth point and meta files, each with its round trip.
    SunrgbdFiles,
}

impl Target {
    /// Every target.
    pub const ALL: [Target; 5] = [
        Target::McapReader,
        Target::CdrImage,
        Target::MissionToml,
        Target::ModelSidecar,
        Target::SunrgbdFiles,
    ];

    /// The cargo-fuzz name, also the corpus directory `fuzz/corpus/<name>`.
    pub fn name(self) -> &'static str {
        match self {
            Target::McapReader => "mcap_reader",
            Target::CdrImage => "cdr_image",
            Target::MissionToml => "mission_toml",
            Target::ModelSidecar => "model_sidecar",
            Target::SunrgbdFiles => "sunrgbd_files",
        }
    }

    /// Runs the target's body on `data`, then checks the allocation limit.
    pub fn run(self, data: &[u8]) {
        match self {
            Target::McapReader => mcap_reader(data),
            Target::CdrImage => cdr_image(data),
            Target::MissionToml => mission_toml(data),
            Target::ModelSidecar => model_sidecar(data),
            Target::SunrgbdFiles => sunrgbd_files(data),
        }
        check_allocations();
    }
}

/// The MCAP reader on a file's bytes; every CDR message's payload goes through
/// [`cdr_image`] as replay would decode it.
pub fn mcap_reader(data: &[u8]) {
    let mut seen = 0u64;
    let result = read_messages_from_bytes(data, Path::new("fuzz.mcap"), |m| {
        seen += 1;
        if m.channel.message_encoding == "cdr" {
            cdr_image(m.data);
        }
        true
    });
    match result {
        Ok(report) => {
            assert_eq!(report.messages, seen, "{report:?}");
            assert!(report.bytes_read <= data.len() as u64, "{report:?}");
            for (offset, _) in &report.skipped_chunks {
                assert!(*offset < data.len() as u64, "{report:?}");
            }
            let _ = report.end_text();
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
}

/// A CDR payload decoded as an Image (then as RGB and as depth) and as a CameraInfo
/// (then its intrinsics).
pub fn cdr_image(data: &[u8]) {
    if let Ok(img) = cdr::decode::<Image>(data) {
        let pixels = img.width as usize * img.height as usize;
        match decode_rgb(&img) {
            Ok(rgb) => assert_eq!(rgb.rgb.len(), pixels * 3, "{}", img.encoding),
            Err(e) => {
                let _ = (e.kind(), e.to_string());
            }
        }
        match decode_depth(&img) {
            Ok(d) => {
                assert_eq!(d.depth_m.len(), pixels, "{}", img.encoding);
                assert!(
                    d.depth_m
                        .iter()
                        .all(|v| v.is_nan() || (v.is_finite() && *v > 0.0))
                );
            }
            Err(e) => {
                let _ = (e.kind(), e.to_string());
            }
        }
        let again = cdr::encode(&img).expect("a decoded Image encodes");
        assert_eq!(cdr::decode::<Image>(&again).as_ref(), Ok(&img));
    }
    if let Ok(info) = cdr::decode::<CameraInfo>(data) {
        match intrinsics(&info) {
            Ok(k) => {
                assert!(k.is_valid(), "{k:?}");
                assert!(k.cx.is_finite() && k.cy.is_finite(), "{k:?}");
            }
            Err(e) => {
                let _ = (e.kind(), e.to_string());
            }
        }
    }
}

/// The embedded taxonomy, parsed once.
fn taxonomy() -> &'static Taxonomy {
    static TAXONOMY: OnceLock<Taxonomy> = OnceLock::new();
    TAXONOMY.get_or_init(Taxonomy::embedded)
}

/// A mission file parsed, then validated against the embedded taxonomy and an empty
/// plugin registry (so a named plugin is an unknown-plugin error with its line).
pub fn mission_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match Mission::from_toml_str(text, "fuzz.toml") {
        Ok(mission) => {
            if let Err(e) = mission.validate(taxonomy(), &PluginRegistry::new()) {
                let _ = e.to_string();
            }
            for role in mission.file.plugins.keys() {
                let _ = mission.plugin_settings(role, "none");
            }
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
}

/// A model sidecar parsed; one that parses writes TOML that parses back to the same TOML.
pub fn model_sidecar(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("fuzz.toml");
    match ModelSidecar::parse(text, path) {
        Ok(sidecar) => {
            let written = sidecar.to_toml();
            let back = ModelSidecar::parse(&written, path)
                .unwrap_or_else(|e| panic!("a sidecar's own TOML parses back: {e}\n{written}"));
            assert_eq!(back.to_toml(), written);
            for key in sidecar.thresholds.keys() {
                let _ = (sidecar.threshold_f64(key), sidecar.threshold_list(key));
            }
            for t in sidecar.inputs.iter().chain(&sidecar.outputs) {
                let _ = t.shape.iter().map(|d| d.to_string()).collect::<Vec<_>>();
                let _ = t.dtype.to_string();
            }
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
}

/// The text files of the SUN RGB-D layout: the same bytes as a label file, a calib file,
/// a depth point file and a meta file. Whatever parses is written and must read back
/// equal (the writers promise bit-exact round trips).
pub fn sunrgbd_files(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("fuzz.txt");
    let shown = |e: garvey_dataset::DatasetError| {
        let _ = e.to_string();
    };
    match label::parse_labels(text, path) {
        Ok(labels) => {
            let written = label::labels_to_text(&labels);
            assert_eq!(
                label::parse_labels(&written, path).as_ref().ok(),
                Some(&labels)
            );
            for l in &labels {
                let _ = (l.heading(), l.to_oriented_box(), l.problem());
            }
        }
        Err(e) => shown(e),
    }
    match Calib::parse(text, path) {
        Ok(calib) => {
            assert_eq!(Calib::parse(&calib.to_text(), path).ok(), Some(calib));
        }
        Err(e) => shown(e),
    }
    match depth::parse_depth(text, path) {
        Ok(points) => {
            let written = depth::depth_to_text(&points);
            assert_eq!(
                depth::parse_depth(&written, path).as_ref().ok(),
                Some(&points)
            );
        }
        Err(e) => shown(e),
    }
    match FrameMeta::parse(text, path) {
        Ok(meta) => {
            assert_eq!(FrameMeta::parse(&meta.to_text(), path).ok(), Some(meta));
        }
        Err(e) => shown(e),
    }
}

/// The largest single allocation asked for so far.
static LARGEST: AtomicUsize = AtomicUsize::new(0);

/// The system allocator, noting the largest single request. Installed as the global
/// allocator by the fuzz targets and the stable corpus test; [`Target::run`] panics when
/// a request was larger than [`ALLOC_LIMIT`] (libFuzzer's `-malloc_limit_mb` says the
/// same under cargo-fuzz, with the stack of the allocation).
pub struct CapAlloc;

fn note(size: usize) {
    LARGEST.fetch_max(size, Ordering::Relaxed);
}

// SAFETY: every call is passed on unchanged to the system allocator.
unsafe impl GlobalAlloc for CapAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        // SAFETY: the caller's contract is the system allocator's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size);
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// The largest single allocation asked for so far (0 when [`CapAlloc`] is not the global
/// allocator).
pub fn largest_allocation() -> usize {
    LARGEST.load(Ordering::Relaxed)
}

/// Panics when an allocation so far was larger than [`ALLOC_LIMIT`].
pub fn check_allocations() {
    let largest = largest_allocation();
    assert!(
        largest <= ALLOC_LIMIT,
        "an allocation of {largest} bytes, more than the {ALLOC_LIMIT}-byte limit"
    );
}
