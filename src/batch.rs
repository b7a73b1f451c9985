//! Batched evaluation on rayon: N independent inputs, N outputs, bit-for-bit those of a loop
//! of single calls.
//!
//! [`forward`] and [`jacobian`] in kappa_phi coordinates run the structure-of-arrays kernels
//! of `crate::simd` (one configuration per SIMD lane, instruction set chosen at run time);
//! every other batch goes through [`for_each`] with the single-call function.

use crate::error::Result;
use crate::model::{Coordinates, JacobianKind};
use crate::robot::{Point, Robot};
use crate::simd::{self, GroupSpec};
use pulp::{Simd, WithSimd};
use rayon::prelude::*;

/// Below this many items the thread hand-off costs more than it saves.
const SERIAL_BELOW: usize = 64;

/// Items per rayon task of the SIMD kernels (a multiple of every lane count).
const CHUNK: usize = 256;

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

/// Runs `f(items, outputs)` over chunks of [`CHUNK`] items in parallel (serially for few).
fn for_chunks<F>(
    input: &[f64],
    in_stride: usize,
    output: &mut [f64],
    out_stride: usize,
    f: F,
) -> Result<()>
where
    F: Fn(&[f64], &mut [f64]) -> Result<()> + Sync,
{
    let n = input.len().checked_div(in_stride).unwrap_or(0);
    if n < SERIAL_BELOW {
        return f(input, output);
    }
    input
        .par_chunks(CHUNK * in_stride)
        .zip(output.par_chunks_mut(CHUNK * out_stride))
        .try_for_each(|(x, y)| f(x, y))
}

/// Frames Σ0 … Σm of N configurations (rows of `input`, 2m each) into `out` (16·(m+1) each):
/// [`Robot::forward_into`] on every row.
pub fn forward(robot: &Robot, input: &[f64], coords: Coordinates, out: &mut [f64]) -> Result<()> {
    let (nq, no) = (robot.n_config(), 16 * (robot.n_segments() + 1));
    if coords != Coordinates::KappaPhi {
        return for_each(input, nq, out, no, |x, y| robot.forward_into(x, coords, y));
    }
    let lens: Vec<f64> = robot.segments().iter().map(|s| s.length()).collect();
    let limits: Vec<f64> = lens.iter().map(|l| l.max(1.0)).collect();
    let spec = GroupSpec {
        lens: &lens,
        limits: &limits,
        conv: robot.convention(),
        kind: JacobianKind::Spatial,
        n_config: nq,
    };
    for_chunks(input, nq, out, no, |x, y| {
        dispatch(Kernel {
            spec: &spec,
            input: x,
            out: y,
            out_len: no,
            single: &|x: &[f64], y: &mut [f64]| robot.forward_into(x, coords, y),
            jacobian: false,
        })
    })
}

/// The 6 × 2m Jacobians of N configurations (rows of `input`) into `out` (12m each):
/// [`Robot::jacobian_into`] on every row.
pub fn jacobian(
    robot: &Robot,
    input: &[f64],
    coords: Coordinates,
    point: Point,
    kind: JacobianKind,
    out: &mut [f64],
) -> Result<()> {
    let (nq, no) = (robot.n_config(), 6 * robot.n_config());
    let single = |x: &[f64], y: &mut [f64]| robot.jacobian_into(x, coords, point, kind, y);
    let located = robot.locate(point)?;
    let (Coordinates::KappaPhi, Some((last, sigma))) = (coords, located) else {
        return for_each(input, nq, out, no, single);
    };
    let mut lens: Vec<f64> = robot.segments()[..=last]
        .iter()
        .map(|s| s.length())
        .collect();
    let limits: Vec<f64> = robot
        .segments()
        .iter()
        .map(|s| s.length().max(1.0))
        .collect();
    lens[last] = sigma;
    let spec = GroupSpec {
        lens: &lens,
        limits: &limits,
        conv: robot.convention(),
        kind,
        n_config: nq,
    };
    for_chunks(input, nq, out, no, |x, y| {
        dispatch(Kernel {
            spec: &spec,
            input: x,
            out: y,
            out_len: no,
            single: &single,
            jacobian: true,
        })
    })
}

/// The instruction set the batch kernels run on, on this CPU (pulp's run-time detection):
/// "x86-v4" (AVX-512, 8 lanes), "x86-v3" (AVX2 + FMA, 4 lanes) or "scalar" (1 lane).
pub fn simd_level() -> &'static str {
    struct Level;
    impl WithSimd for Level {
        type Output = &'static str;
        #[inline(always)]
        fn with_simd<S: Simd>(self, s: S) -> &'static str {
            simd::level_name(s)
        }
    }
    dispatch(Level)
}

/// Runs `op` on the best instruction set of this CPU (pulp's run-time detection); tests can
/// force the one-lane scalar set on their thread.
fn dispatch<Op: WithSimd>(op: Op) -> Op::Output {
    #[cfg(test)]
    if tests::FORCE_SCALAR.with(|f| f.get()) {
        return op.with_simd(pulp::Scalar::new());
    }
    pulp::Arch::new().dispatch(op)
}

/// One chunk of a batch on instruction set `S`: groups of `lanes` configurations.
struct Kernel<'a, F> {
    spec: &'a GroupSpec<'a>,
    input: &'a [f64],
    out: &'a mut [f64],
    /// Output values per configuration.
    out_len: usize,
    /// The single-call function, for groups the lane kernels do not cover.
    single: &'a F,
    jacobian: bool,
}

impl<F> WithSimd for Kernel<'_, F>
where
    F: Fn(&[f64], &mut [f64]) -> Result<()>,
{
    type Output = Result<()>;

    #[inline(always)]
    fn with_simd<S: Simd>(self, s: S) -> Result<()> {
        let Kernel {
            spec,
            input,
            out,
            out_len: no,
            single,
            jacobian,
        } = self;
        let nq = spec.n_config;
        let lanes = simd::lanes::<S>();
        let out_ptr_len = (out.as_ptr(), out.len());
        let mut scratch = simd::Scratch::new(spec);
        let group_out = lanes * no;
        for (g, (x, y)) in input
            .chunks(lanes * nq)
            .zip(out.chunks_mut(group_out))
            .enumerate()
        {
            // the next group's output lines, requested while this group computes: an output
            // that is not in cache would otherwise stall each store on its line's read
            if let Some(next) = out_next(g, group_out, out_ptr_len) {
                prefetch(next);
            }
            let count = x.len() / nq;
            let ok = if jacobian {
                simd::jacobian_group(s, x, count, spec, &mut scratch, y)
            } else {
                simd::forward_group(s, x, count, spec, &mut scratch, y)
            };
            // a lane out of the lane kernels' range, or an invalid row: the single calls,
            // whose error is then that of a loop
            if !ok {
                for (xi, yi) in x.chunks_exact(nq).zip(y.chunks_exact_mut(no)) {
                    single(xi, yi)?;
                }
            }
        }
        Ok(())
    }
}

/// The part of the output `(ptr, len)` after group `g` (groups of `group_out` values), at most
/// one group long; None past the end.
#[inline(always)]
fn out_next(
    g: usize,
    group_out: usize,
    (ptr, len): (*const f64, usize),
) -> Option<(*const f64, usize)> {
    let start = (g + 1) * group_out;
    (start < len).then(|| {
        // SAFETY: start < len, inside the output
        (unsafe { ptr.add(start) }, group_out.min(len - start))
    })
}

/// Hints the CPU to bring `(ptr, len)` (f64 values) into cache: one prefetch per 64-byte line.
/// A hint only: it reads nothing and cannot fault; no-op off x86-64.
#[inline(always)]
fn prefetch((ptr, len): (*const f64, usize)) {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        for i in (0..len).step_by(8) {
            // SAFETY: a prefetch of an address inside the output (i < len); prefetches have
            // no architectural effect (SSE, on every x86-64)
            unsafe { _mm_prefetch::<_MM_HINT_T0>(ptr.add(i).cast::<i8>()) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (ptr, len);
}

#[cfg(test)]
mod tests;
