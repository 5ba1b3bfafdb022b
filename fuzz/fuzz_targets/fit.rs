//! Fuzz target: the whole pipeline after reading (label renaming, conditioning, static
//! calibration, Steps 1–3, v-markers, every output, the exports, the report, the skin analysis)
//! on a trial that the bytes describe as edits of a simulated walk (see `fit_body.rs`). Any
//! panic, non-finite output or non-rotation posture is a finding; errors are fine.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "../fit_body.rs"]
mod fit_body;

fuzz_target!(|data: &[u8]| {
    fit_body::run(data);
});
