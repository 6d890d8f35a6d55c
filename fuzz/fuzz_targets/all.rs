//! Every target of `examples/fuzz.rs`, driven by libFuzzer: the first byte picks the target,
//! the next eight seed it.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[allow(dead_code)]
#[path = "../../examples/fuzz.rs"]
mod driver;

fuzz_target!(|data: &[u8]| driver::run_bytes(data));
