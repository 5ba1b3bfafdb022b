//! The frames of a table (one row each: CSV, TRC) formatted into text and written in order,
//! in blocks of frames spread over rayon's pool when it has more than one thread.
//!
//! Formatting the numbers is most of writing an output folder (a fit of a million frames
//! writes over a hundred million of them), and the output folder's files are written side by
//! side, so a run is as long as its largest file takes to format. Rows are independent of
//! each other, so one file's rows are cut into blocks of [`BLOCK_FRAMES`] frames: a wave of
//! blocks (two per thread) is formatted in parallel into buffers that are then written in
//! frame order, and the next wave is formatted while nothing else waits. The text does not
//! depend on the number of threads: every row is made the same way, only elsewhere. On a
//! pool of one thread (or a table of a few blocks) it is the plain loop, one row after the
//! other into a buffer handed on whenever it holds [`CHUNK`] bytes, with nothing kept but
//! that buffer. Memory is bounded by the wave: two blocks' text per thread.
//!
//! A block is small (a few hundred kilobytes of text at most), so that its text is still in
//! the processor's cache when it is copied to the file: blocks of 4,096 frames (2.5 MB of
//! `vmarkers.trc`) made the output folder of a million-frame fit slower on 2 cores than
//! formatting each file on one thread (write 3.1 s against 2.3 s), blocks of 256 frames as
//! fast or faster (2.1–2.3 s). Measured on 2 cores (`cargo bench --bench e2e`, and `linkfit
//! convert` of a million frames of 14 markers to TRC: 1.8–2.0 s → 1.5–1.7 s); the gain grows
//! with the cores, the largest file no longer bounding the folder.

use std::io::Write;

use rayon::prelude::*;

use crate::atomic::CHUNK;

/// Frames in a block of rows formatted on one thread (see the module documentation).
pub const BLOCK_FRAMES: usize = 256;

/// Writes the rows of frames `0..n_frames` into `w`, in order: `row(t, buf)` appends frame
/// `t`'s row to `buf`.
pub fn write_rows<W, R>(w: &mut W, n_frames: usize, row: R) -> std::io::Result<()>
where
    W: Write,
    R: Fn(usize, &mut Vec<u8>) + Sync,
{
    write_rows_with(w, n_frames, || (), |(), t, buf| row(t, buf))
}

/// [`write_rows`] with a scratch value for the rows: `row(state, t, buf)` appends
/// frame `t`'s row to `buf`, with `state` a scratch value made by `new_state` for each run of
/// rows on one thread (a block, or the whole table on one thread), so that a row can use a
/// buffer of its own without allocating; a row must not depend on what an earlier row left
/// in it.
pub fn write_rows_with<W, S, N, R>(
    w: &mut W,
    n_frames: usize,
    new_state: N,
    row: R,
) -> std::io::Result<()>
where
    W: Write,
    N: Fn() -> S + Sync,
    R: Fn(&mut S, usize, &mut Vec<u8>) + Sync,
{
    let threads = rayon::current_num_threads();
    let blocks = n_frames.div_ceil(BLOCK_FRAMES);
    if threads < 2 || blocks < 2 {
        let mut state = new_state();
        let mut buf = Vec::with_capacity(2 * CHUNK);
        for t in 0..n_frames {
            row(&mut state, t, &mut buf);
            if buf.len() >= CHUNK {
                w.write_all(&buf)?;
                buf.clear();
            }
        }
        return w.write_all(&buf);
    }
    let wave = 2 * threads;
    let mut bufs: Vec<Vec<u8>> = vec![Vec::new(); wave.min(blocks)];
    for first in (0..blocks).step_by(wave) {
        let n = wave.min(blocks - first);
        bufs[..n].par_iter_mut().enumerate().for_each(|(k, buf)| {
            buf.clear();
            let mut state = new_state();
            let start = (first + k) * BLOCK_FRAMES;
            for t in start..(start + BLOCK_FRAMES).min(n_frames) {
                row(&mut state, t, buf);
            }
        });
        for buf in &bufs[..n] {
            w.write_all(buf)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows `t: t²` for `n` frames, as one string.
    fn expected(n: usize) -> String {
        (0..n).map(|t| format!("{t}: {}\n", t * t)).collect()
    }

    fn written(n: usize, threads: usize) -> String {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut out = Vec::new();
        pool.install(|| {
            write_rows_with(
                &mut out,
                n,
                String::new,
                |scratch: &mut String, t, buf: &mut Vec<u8>| {
                    scratch.clear();
                    scratch.push_str(&format!("{t}: {}\n", t * t));
                    buf.extend_from_slice(scratch.as_bytes());
                },
            )
        })
        .unwrap();
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn rows_come_in_frame_order_whatever_the_threads() {
        // Empty, one row, less than a block, one block, a wave and a bit, many waves.
        for n in [
            0,
            1,
            17,
            BLOCK_FRAMES,
            5 * BLOCK_FRAMES + 3,
            23 * BLOCK_FRAMES - 1,
        ] {
            let want = expected(n);
            for threads in [1, 2, 3, 8] {
                assert_eq!(written(n, threads), want, "{n} frames on {threads} threads");
            }
        }
    }

    #[test]
    fn a_failing_writer_stops_the_rows() {
        struct Full;
        impl Write for Full {
            fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
                Err(std::io::Error::other("disk full"))
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let r = pool.install(|| {
                write_rows(&mut Full, 3 * BLOCK_FRAMES, |t, buf| {
                    buf.extend_from_slice(format!("{t}\n").as_bytes())
                })
            });
            assert_eq!(r.unwrap_err().to_string(), "disk full");
        }
    }
}
