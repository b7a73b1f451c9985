//! Batched evaluation on rayon: N independent inputs, N outputs, each computed by the same
//! single-call function so results are bit-for-bit those of a loop.

use crate::error::Result;
use rayon::prelude::*;

/// Runs `f(input_chunk, output_chunk)` over N chunks in parallel; the first error wins.
pub fn for_each<F>(
    input: &[f64],
    in_stride: usize,
    output: &mut [f64],
    out_stride: usize,
    f: F,
) -> Result<()>
where
    F: Fn(&[f64], &mut [f64]) -> Result<()> + Sync,
{
    // Below this many items the thread hand-off costs more than it saves.
    const SERIAL_BELOW: usize = 64;
    let n = input.len().checked_div(in_stride).unwrap_or(0);
    if n < SERIAL_BELOW {
        for (x, y) in input
            .chunks_exact(in_stride)
            .zip(output.chunks_exact_mut(out_stride))
        {
            f(x, y)?;
        }
        return Ok(());
    }
    input
        .par_chunks_exact(in_stride)
        .zip(output.par_chunks_exact_mut(out_stride))
        .with_min_len(16)
        .try_for_each(|(x, y)| f(x, y))
}
