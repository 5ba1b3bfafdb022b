//! The `fit` fuzz target's body (`fuzz/fit_body.rs`, the same file cargo-fuzz builds) on inputs
//! drawn from fixed seeds: the whole pipeline after reading, on trials edited into degenerate
//! shapes, must end in a result whose every output is finite or in a clear error.
//!
//! `LINKFIT_FUZZ_SCALE=N` runs N times as many inputs; `LINKFIT_FUZZ_ONLY=K` reruns input K.
//! Coverage-guided runs: `cd fuzz && cargo +nightly fuzz run fit`.

mod common;
#[path = "../fuzz/fit_body.rs"]
mod fit_body;

use linkfit::simulate::Rng;

/// Input `k`: 4 header bytes, then up to 40 edits (mostly few), a third of them aimed at one
/// frame.
fn input(k: u64) -> Vec<u8> {
    let mut rng = Rng::new(0x5eed, k);
    let most = 1 + rng.below(40);
    let edits = rng.below(most) as usize;
    let mut b: Vec<u8> = (0..4).map(|_| rng.below(256) as u8).collect();
    let hot_frame = rng.below(256) as u8;
    for _ in 0..edits {
        let mut e = [0u8; 4];
        for x in &mut e {
            *x = rng.below(256) as u8;
        }
        if rng.below(3) == 0 {
            e[1] = hot_frame;
        }
        b.extend_from_slice(&e);
    }
    b
}

#[test]
fn the_fit_fuzz_target_on_seeded_inputs_finds_nothing() {
    let scale: u64 = std::env::var("LINKFIT_FUZZ_SCALE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let only: Option<u64> = std::env::var("LINKFIT_FUZZ_ONLY")
        .ok()
        .and_then(|s| s.parse().ok());
    let runs: Vec<u64> = match only {
        Some(k) => vec![k],
        None => (0..3000 * scale).collect(),
    };
    let (mut fitted, mut refused) = (0usize, 0usize);
    let mut findings = Vec::new();
    for &k in &runs {
        let data = input(k);
        match std::panic::catch_unwind(|| fit_body::run(&data)) {
            Ok(fit_body::Outcome::Fitted) => fitted += 1,
            Ok(fit_body::Outcome::Refused) => refused += 1,
            Err(e) => {
                let msg = e
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                findings.push(format!("input {k} (LINKFIT_FUZZ_ONLY={k}): {msg}"));
            }
        }
    }
    common::need::tell(&format!(
        "fit fuzz body: {} inputs: {fitted} fitted with finite outputs, {refused} clear errors, {} findings",
        runs.len(),
        findings.len()
    ));
    assert!(findings.is_empty(), "{}", findings.join("\n"));
    // Both outcomes are reached: the inputs are neither all hopeless nor all harmless.
    if only.is_none() {
        assert!(
            fitted > runs.len() / 20 && refused > runs.len() / 20,
            "{fitted} / {refused}"
        );
    }
}
