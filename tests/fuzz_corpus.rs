//! The fuzz targets' bodies (`fuzz/src/lib.rs`) on stable, bounded for CI: every committed
//! corpus file (`fuzz/corpus/<target>/`) through every target, then seeded random
//! mutations of each target's corpus (bit flips, byte changes, interesting numbers,
//! deletions, insertions, duplications, splices, truncations) for a few seconds per
//! target. A body panics on a panic in garvey, a broken round trip or an allocation over
//! 256 MiB (the allocator below notes every request); the failing input is written to
//! `CARGO_TARGET_TMPDIR` and named in the failure.
//!
//! `GARVEY_FUZZ_SECONDS` (default 3; `.ci/run` sets 20) sets the seconds per target and
//! `GARVEY_FUZZ_SEED` the mutation seed. The long, coverage-guided runs are cargo-fuzz's
//! (`tools/fuzz.sh`).

#[path = "../fuzz/src/lib.rs"]
mod fuzz;

use fuzz::{ALLOC_LIMIT, CapAlloc, Target};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

#[global_allocator]
static ALLOC: CapAlloc = CapAlloc;

/// The committed corpus may not outgrow this (all targets together).
const CORPUS_MAX_BYTES: u64 = 1 << 20;

fn corpus_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus")
}

/// A target's committed corpus, by file name.
fn corpus(t: Target) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = corpus_root().join(t.name());
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("corpus entry").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let bytes = std::fs::read(&p).expect("read a corpus file");
            (p, bytes)
        })
        .collect()
}

/// Runs `t` on `data`; a panic becomes a failure that names the input, which is kept.
fn run_or_report(t: Target, data: &[u8], what: &str) {
    if catch_unwind(AssertUnwindSafe(|| t.run(data))).is_err() {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-failures");
        std::fs::create_dir_all(&dir).expect("create the failure directory");
        let kept = dir.join(format!("{}-{:016x}", t.name(), fnv1a(data)));
        std::fs::write(&kept, data).expect("keep the failing input");
        panic!(
            "{} panicked on {what} ({} bytes, kept as {}; reproduce with \
             `cargo +nightly fuzz run {} {}`)",
            t.name(),
            data.len(),
            kept.display(),
            t.name(),
            kept.display()
        );
    }
}

fn fnv1a(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    })
}

#[test]
fn the_corpus_is_small_and_every_target_has_one() {
    let mut total = 0;
    for t in Target::ALL {
        let files = corpus(t);
        assert!(files.len() >= 3, "{}: {} seeds", t.name(), files.len());
        total += files.iter().map(|(_, b)| b.len() as u64).sum::<u64>();
    }
    assert!(total < CORPUS_MAX_BYTES, "the corpus is {total} bytes");
}

#[test]
fn every_corpus_file_through_every_target() {
    for seeds_of in Target::ALL {
        for (path, bytes) in corpus(seeds_of) {
            for t in Target::ALL {
                run_or_report(t, &bytes, &path.display().to_string());
            }
        }
    }
    assert!(
        fuzz::largest_allocation() > 0,
        "the counting allocator is installed"
    );
    assert!(fuzz::largest_allocation() <= ALLOC_LIMIT);
}

/// xorshift64*: small, seeded, good enough to pick mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Uniform in `0..n` (`n > 0`).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Bytes that matter to the text formats: digits, signs, separators, TOML punctuation.
const TEXT_BYTES: &[u8] = b"0123456789-+.eE \n\t\r=[]{}\",#'_abcnfiNI";

/// Numbers that sit on boundaries, for length and size fields.
const INTERESTING: [u64; 10] = [
    0,
    1,
    0x7f,
    0xff,
    0x7fff,
    0xffff,
    0x7fff_ffff,
    0xffff_ffff,
    1 << 28,
    u64::MAX,
];

/// One to eight random edits of `input`, sometimes spliced with `other`.
fn mutate(rng: &mut Rng, input: &[u8], other: &[u8]) -> Vec<u8> {
    let mut b = input.to_vec();
    for _ in 0..1 + rng.below(8) {
        let len = b.len();
        match rng.below(10) {
            0 if len > 0 => {
                let i = rng.below(len);
                b[i] ^= 1 << rng.below(8);
            }
            1 if len > 0 => {
                let i = rng.below(len);
                b[i] = rng.next() as u8;
            }
            2 if len > 0 => {
                let i = rng.below(len);
                b[i] = TEXT_BYTES[rng.below(TEXT_BYTES.len())];
            }
            3 if len > 0 => {
                // An interesting number over 1, 2, 4 or 8 bytes, little- or big-endian.
                let width = 1 << rng.below(4);
                let v = INTERESTING[rng.below(INTERESTING.len())];
                let bytes = if rng.below(2) == 0 {
                    v.to_le_bytes()
                } else {
                    v.to_be_bytes()
                };
                let i = rng.below(len);
                for (k, x) in bytes.iter().take(width).enumerate() {
                    if let Some(slot) = b.get_mut(i + k) {
                        *slot = *x;
                    }
                }
            }
            4 if len > 0 => {
                let i = rng.below(len);
                let n = 1 + rng.below((len - i).min(64));
                b.drain(i..i + n);
            }
            5 => {
                let i = rng.below(len + 1);
                let n = 1 + rng.below(16);
                let text = rng.below(2) == 0;
                let ins: Vec<u8> = (0..n)
                    .map(|_| {
                        if text {
                            TEXT_BYTES[rng.below(TEXT_BYTES.len())]
                        } else {
                            rng.next() as u8
                        }
                    })
                    .collect();
                b.splice(i..i, ins);
            }
            6 if len > 0 => {
                let i = rng.below(len);
                let n = 1 + rng.below((len - i).min(256));
                let copy = b[i..i + n].to_vec();
                let at = rng.below(len + 1);
                b.splice(at..at, copy);
            }
            7 if !other.is_empty() => {
                let i = rng.below(other.len());
                let n = 1 + rng.below((other.len() - i).min(512));
                let at = rng.below(len + 1);
                b.splice(at..at, other[i..i + n].iter().copied());
            }
            8 if len > 0 => b.truncate(rng.below(len)),
            _ => {}
        }
    }
    b
}

fn seconds_per_target() -> Duration {
    let s = std::env::var("GARVEY_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 0.0)
        .unwrap_or(3.0);
    Duration::from_secs_f64(s)
}

/// Mutations of `t`'s corpus for [`seconds_per_target`]; returns the executions.
fn mutate_for_a_while(t: Target) -> u64 {
    let seeds: Vec<Vec<u8>> = corpus(t).into_iter().map(|(_, b)| b).collect();
    let base = std::env::var("GARVEY_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
        .unwrap_or(0x9e37_79b9_7f4a_7c15);
    let seed = base ^ fnv1a(t.name().as_bytes());
    let mut rng = Rng(seed | 1);
    let budget = seconds_per_target();
    let start = Instant::now();
    let mut runs = 0u64;
    // The last mutant, to stack edits on now and then.
    let mut last: Vec<u8> = Vec::new();
    while runs == 0 || start.elapsed() < budget {
        let other = &seeds[rng.below(seeds.len())];
        let input = if !last.is_empty() && rng.below(4) == 0 {
            mutate(&mut rng, &last, other)
        } else {
            let seed = &seeds[rng.below(seeds.len())];
            mutate(&mut rng, seed, other)
        };
        run_or_report(
            t,
            &input,
            &format!("mutation {runs} of seed {seed:#x} (GARVEY_FUZZ_SEED={base})"),
        );
        last = input;
        runs += 1;
    }
    eprintln!(
        "{}: {runs} mutations in {:.1} s",
        t.name(),
        start.elapsed().as_secs_f64()
    );
    runs
}

#[test]
fn mutations_mcap_reader() {
    assert!(mutate_for_a_while(Target::McapReader) > 0);
}

#[test]
fn mutations_cdr_image() {
    assert!(mutate_for_a_while(Target::CdrImage) > 0);
}

#[test]
fn mutations_mission_toml() {
    assert!(mutate_for_a_while(Target::MissionToml) > 0);
}

#[test]
fn mutations_model_sidecar() {
    assert!(mutate_for_a_while(Target::ModelSidecar) > 0);
}

#[test]
fn mutations_sunrgbd_files() {
    assert!(mutate_for_a_while(Target::SunrgbdFiles) > 0);
}

/// Writes the seeds that come from garvey's own writers (MCAP files and CDR payloads);
/// the text seeds are copies of the repo's scenarios, sidecars and test fixtures.
/// `cargo test --workspace --test fuzz_corpus -- --ignored write_generated_seeds`
#[test]
#[ignore = "rewrites fuzz/corpus: run by hand when the writers change"]
fn write_generated_seeds() {
    use garvey_record::writer::{ChunkCompression, McapRecorder, RecorderOptions};
    use garvey_ros_msgs::cdr::encode;
    use garvey_ros_msgs::image::{camera_info, depth_image, rgb_image};
    use garvey_ros_msgs::msgs::{Header, StringMsg, Time, Twist};

    let header = |sec: i32| Header {
        stamp: Time { sec, nanosec: 5 },
        frame_id: "zed_left_camera_optical_frame".into(),
    };
    let rgb: Vec<u8> = (0..4 * 2 * 3).map(|i| (i * 10) as u8).collect();
    let depth = [1.5, f32::NAN, 0.0, 2.25, 8.0, -1.0, 0.5, 3.0];
    let k = garvey_core::ecs::CameraIntrinsics::zed2_like(4, 2);
    let mut bgra = rgb_image(header(1), 2, 1, &[1, 2, 3, 4, 5, 6]);
    bgra.encoding = "bgra8".into();
    bgra.step = 10;
    bgra.data = vec![3, 2, 1, 255, 6, 5, 4, 255, 0, 0];
    let mut mm_be = depth_image(header(2), 2, 1, &[]);
    mm_be.encoding = "16UC1".into();
    mm_be.is_bigendian = 1;
    mm_be.step = 4;
    mm_be.data = [1500u16, 0].iter().flat_map(|v| v.to_be_bytes()).collect();

    let cdr_dir = corpus_root().join("cdr_image");
    for (name, bytes) in [
        ("image_rgb8", encode(&rgb_image(header(1), 4, 2, &rgb))),
        ("image_bgra8_padded", encode(&bgra)),
        ("image_32fc1", encode(&depth_image(header(1), 4, 2, &depth))),
        ("image_16uc1_big_endian", encode(&mm_be)),
        ("camera_info", encode(&camera_info(header(1), &k))),
    ] {
        std::fs::write(cdr_dir.join(format!("{name}.cdr")), bytes.unwrap()).unwrap();
    }

    let mcap_dir = corpus_root().join("mcap_reader");
    let tmp = tempfile::tempdir().unwrap();
    for (name, compression) in [
        ("zstd", ChunkCompression::Zstd),
        ("lz4", ChunkCompression::Lz4),
        ("uncompressed", ChunkCompression::None),
    ] {
        let p = tmp.path().join("a.mcap");
        let opts = RecorderOptions {
            compression,
            chunk_size_bytes: 512,
            zstd_level: 1,
        };
        let mut rec = McapRecorder::create(&p, &opts).unwrap();
        let z = "/zed/zed_node";
        for i in 0..2u64 {
            let t = i * 100_000_000;
            let stamp = header(i as i32);
            rec.write_ros(
                &format!("{z}/rgb/camera_info"),
                t,
                &camera_info(stamp.clone(), &k),
            )
            .unwrap();
            rec.write_ros(
                &format!("{z}/rgb/image_rect_color"),
                t,
                &rgb_image(stamp.clone(), 4, 2, &rgb),
            )
            .unwrap();
            rec.write_ros(
                &format!("{z}/depth/depth_registered"),
                t,
                &depth_image(stamp, 4, 2, &depth),
            )
            .unwrap();
            rec.write_ros("/cmd_vel", t, &Twist::planar(0.5, -0.1))
                .unwrap();
            rec.write_ros(
                "/status",
                t,
                &StringMsg {
                    data: format!("tick {i}"),
                },
            )
            .unwrap();
        }
        rec.finish().unwrap();
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(mcap_dir.join(format!("ros2_{name}.mcap")), &bytes).unwrap();
        if compression == ChunkCompression::Zstd {
            // Cut off mid-write: no summary, no footer, half a chunk.
            let cut = &bytes[..bytes.len() * 2 / 3];
            std::fs::write(mcap_dir.join("ros2_zstd_cut.mcap"), cut).unwrap();
        }
    }
}
