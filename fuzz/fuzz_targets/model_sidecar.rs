#![no_main]

use garvey_fuzz::{CapAlloc, Target};
use libfuzzer_sys::fuzz_target;

#[global_allocator]
static ALLOC: CapAlloc = CapAlloc;

fuzz_target!(|data: &[u8]| Target::ModelSidecar.run(data));
