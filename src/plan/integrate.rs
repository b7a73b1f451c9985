//! The time loop: integration of q̇ = method(q, t) by classical RK4, sample interval by
//! sample interval, each in as many substeps as the motion needs; the limits are enforced
//! after every substep, the motion is judged at the end of every substep (against the path
//! interpolated there, see [`super::record`]), and recorded at the path's samples.
//!
//! `dt` is the sampling interval of the tip path, not the integration step. Before each
//! substep, q̇ at its start (the first RK4 stage) fixes its length h ≤ the time left in the
//! interval: the bend angle κℓ of no segment may change by more than [`BEND_STEP`] per
//! substep, and no obstacle distance by more than [`DISTANCE_FRACTION`] · c, clamped to
//! [[`DISTANCE_FLOOR`], [`StepMethod::distance_step`]], c the current minimum clearance, by the bound v̄
//! on the speed of every backbone point (see [`segment_speed_bounds`]), and h ≤
//! [`GAIN_STEP`]/K, K the closed-loop gain (the tip error's time constant). These bounds depend on
//! the motion only, not on `dt`: a finer sampling only ends some substeps at the new sample
//! times. The whole plan may take at most [`substep_budget`] substeps; a plan that needs more
//! fails with its own reason, and the rest of it is not integrated (q is held).
//! Every stage's q̇ is scaled down to `PlanOptions::max_curvature_rate` where it asks for
//! more. A method may ask for substeps whose later stages outgrow the first to be taken
//! again, shorter (`StepMethod::stage_growth`).

use super::constraints::{limit_rate, segment_rate, Limits};
use super::method::{Stage, StepMethod, StepStart};
use super::path::{Interval, TipReference};
use super::record::{Plan, Recorder};
use super::validate::PlanOptions;
use crate::clearance::ClearanceTable;
use crate::dcm::DcmWorkspace;
use crate::error::{Error, Result};
use crate::kinematics::Kinematics;
use crate::model::Coordinates;
use crate::obstacles::Obstacle;
use crate::robot::Robot;
use nalgebra::Vector3;

/// Largest change of a segment's bend angle κℓ per substep (rad).
pub const BEND_STEP: f64 = 0.02;
/// Largest substep, as a fraction of the closed loop's time constant 1/K: the tip error
/// decays as e^(−Kt), which RK4 follows to ≈ (K h)⁵/120 per substep.
pub const GAIN_STEP: f64 = 0.1;
/// Largest change of an obstacle distance per substep, as a fraction of the clearance.
pub const DISTANCE_FRACTION: f64 = 0.25;
/// ... but never less than this (m), so a substep is not shrunk to nothing at contact ...
pub const DISTANCE_FLOOR: f64 = 1e-4;
/// ... and never more than the method's [`StepMethod::distance_step`].
/// Substeps per sample interval the budget of a plan allows on average ...
pub const MAX_SUBSTEPS: usize = 256;
/// ... and at least this many per plan, however few its samples (about a second of planning
/// for a few segments).
pub const MIN_SUBSTEP_BUDGET: usize = 65_536;

/// The most substeps a plan of `t_len` samples may take: 256 per interval on average, and at
/// least [`MIN_SUBSTEP_BUDGET`], so that the budget does not shrink with the sampling.
pub fn substep_budget(t_len: usize) -> usize {
    MAX_SUBSTEPS
        .saturating_mul(t_len.saturating_sub(1))
        .max(MIN_SUBSTEP_BUDGET)
}
/// Retries of one substep before it is taken whatever its stages ...
const MAX_RETRIES: usize = 4;
/// ... each at most this many times shorter than the last.
const RETRY_SHRINK: f64 = 8.0;

/// Everything fixed over a plan.
pub(crate) struct Problem<'a> {
    pub robot: &'a Robot,
    pub reference: &'a TipReference,
    pub obstacles: &'a [Obstacle],
    pub limits: &'a Limits,
    pub options: &'a PlanOptions,
}

/// RK4 buffers (2m values each).
struct Rk4 {
    k: [Vec<f64>; 4],
    qs: Vec<f64>,
    /// q at the start of the substep, and the speed bounds of [`end_speed`] (m values).
    start: Vec<f64>,
    speed: Vec<f64>,
}

/// Runs the plan from q0 (whose kinematics `ws` holds) and returns it judged.
pub(crate) fn run<M: StepMethod>(
    pb: &Problem,
    q0: &[f64],
    method: &mut M,
    ws: &mut DcmWorkspace,
) -> Result<Plan> {
    let (robot, opt) = (pb.robot, pb.options);
    let t_len = pb.reference.len();
    let n_points = method.alphas().len();
    let influence = method.influence();
    let mut rec = Recorder::new(robot, opt.coords, pb.reference, pb.obstacles, opt, n_points);
    rec.influence = influence;
    let mut table = ClearanceTable::new(robot.n_segments(), pb.obstacles.len());
    let wanted = method.wanted_segments().to_vec();
    let mut q = q0.to_vec();
    let n = q.len();
    let mut rk = Rk4 {
        k: std::array::from_fn(|_| vec![0.0; n]),
        qs: vec![0.0; n],
        start: vec![0.0; n],
        speed: vec![0.0; robot.n_segments()],
    };
    rec.sample(0, &q, ws, &mut table, &wanted)?;
    let (budget, mut total) = (substep_budget(t_len), 0usize);
    for i in 0..t_len - 1 {
        let interval = pb.reference.interval(i);
        let dt = pb.reference.dt;
        let t0 = i as f64 * dt;
        let (mut tau, mut count, mut limited) = (0.0, 0, false);
        let (mut max_h, mut retries) = (f64::INFINITY, 0);
        loop {
            method.begin_step(&start(pb, &q, t0 + tau, i, ws, &table))?;
            if count == 0 {
                rec.alphas(i, method.alphas());
            }
            if total >= budget {
                // the rest is not integrated: q is held
                rec.exhausted(t0 + tau, budget);
                break;
            }
            let step = Substep {
                interval: &interval,
                tau,
                left: dt - tau,
                t0,
                clearance: &table,
                influence,
                distance_step: method.distance_step(),
                max_h,
                growth: method.stage_growth().filter(|_| retries < MAX_RETRIES),
            };
            rk.start.copy_from_slice(&q);
            let (h, lim, speed) = match substep(pb, &step, &mut q, method, ws, &mut rk)? {
                Taken { h, limited, speed } => (h, limited, speed),
                Retry { h } => {
                    // the kinematics of q again, for the same start
                    ws.load(robot, &q, opt.coords)?;
                    (max_h, retries) = (h, retries + 1);
                    continue;
                }
            };
            (max_h, retries) = (f64::INFINITY, 0);
            limited |= lim;
            if let Some(j) = q.iter().position(|x| !x.is_finite()) {
                return Err(Error::Singular {
                    arg: "damping",
                    reason: format!(
                        "the integration diverged at step {i} (q[{j}] = {}); increase damping",
                        q[j]
                    ),
                });
            }
            pb.limits.saturate(robot, &mut q, opt.coords, |seg, what| {
                rec.clip(i + 1, seg, what)
            })?;
            if let Some(msg) = method.shortfall() {
                rec.shortfall(msg);
            }
            ws.load(robot, &q, opt.coords)?;
            if !pb.obstacles.is_empty() {
                let v = speed.max(end_speed(pb, &q, h, ws.kinematics(), &mut rk));
                rec.travel(v * h);
            }
            count += 1;
            total += 1;
            if h >= dt - tau {
                break;
            }
            tau += h;
            let c = table.update(
                robot,
                &q,
                opt.coords,
                ws.frames(),
                pb.obstacles,
                influence,
                &wanted,
            );
            rec.substep_end(t0 + tau, &interval, tau, &q, ws, &table, c);
        }
        rec.plan.substeps[i] = count;
        rec.plan.rate_limited[i + 1] = limited;
        rec.sample(i + 1, &q, ws, &mut table, &wanted)?;
    }
    // the α the last sample would start a step with
    method.begin_step(&start(
        pb,
        &q,
        (t_len - 1) as f64 * pb.reference.dt,
        t_len - 1,
        ws,
        &table,
    ))?;
    rec.alphas(t_len - 1, method.alphas());
    Ok(rec.finish())
}

fn start<'a>(
    pb: &'a Problem,
    q: &'a [f64],
    t: f64,
    interval: usize,
    ws: &'a DcmWorkspace,
    table: &'a ClearanceTable,
) -> StepStart<'a> {
    StepStart {
        robot: pb.robot,
        coords: pb.options.coords,
        q,
        t,
        interval,
        frames: ws.frames(),
        obstacles: pb.obstacles,
        clearance: table,
    }
}

/// Where a substep starts: τ into the interval (time t0 + τ), `left` the time to its end.
struct Substep<'a> {
    interval: &'a Interval,
    tau: f64,
    left: f64,
    t0: f64,
    /// Exact closest approaches at the start.
    clearance: &'a ClearanceTable,
    /// The distance within which the method's pairs are exact and their change is capped (m).
    influence: f64,
    /// The method's largest obstacle-distance change per substep (m).
    distance_step: f64,
    /// Upper bound of h (s): +inf, or the length a rejected try of this substep asked for.
    max_h: f64,
    /// The growth of |q̇| over the stages that makes the substep be taken again
    /// ([`StepMethod::stage_growth`]); None: not checked.
    growth: Option<f64>,
}

/// What [`substep`] did.
enum Outcome {
    /// Taken: q advanced by h; whether a stage was rate-limited; a bound (m/s) on the speed
    /// of every backbone point over the substep.
    Taken { h: f64, limited: bool, speed: f64 },
    /// Not taken (q unchanged): a later stage's q̇ outgrew the first; try again with ≤ h.
    Retry { h: f64 },
}
use Outcome::{Retry, Taken};

/// The substep length for q̇ = `k1` at q (whose kinematics `kin` holds): the bounds of the
/// module documentation. The distance of every exactly evaluated pair changes at most at the
/// speed bound of its segment; the pairs not evaluated exactly at the largest bound.
///
/// Returns h and the largest speed bound v̄ (m/s) over the segments.
fn step_length(
    pb: &Problem,
    q: &[f64],
    k1: &[f64],
    kin: &Kinematics,
    st: &Substep,
) -> Result<(f64, f64)> {
    let (robot, coords) = (pb.robot, pb.options.coords);
    let mut h = st.left.min(st.max_h);
    if pb.options.gain > 0.0 {
        h = h.min(GAIN_STEP / pb.options.gain);
    }
    for (seg, s) in robot.segments().iter().enumerate() {
        let r = segment_rate(q, k1, coords, seg);
        if r * s.length() * h > BEND_STEP {
            h = BEND_STEP / (r * s.length());
        }
    }
    let mut speed = [0.0; SPEED_STACK];
    let mut heap = Vec::new();
    let speed: &mut [f64] = if robot.n_segments() <= SPEED_STACK {
        &mut speed[..robot.n_segments()]
    } else {
        heap.resize(robot.n_segments(), 0.0);
        &mut heap
    };
    segment_speed_bounds(robot, q, k1, coords, kin, speed);
    let vmax = speed.iter().copied().fold(0.0, f64::max);
    for c in st.clearance.exact() {
        let v = speed[c.segment];
        let dmax = if c.clearance < st.influence {
            (DISTANCE_FRACTION * c.clearance).clamp(DISTANCE_FLOOR, st.distance_step)
        } else {
            (DISTANCE_FRACTION * c.clearance).max(DISTANCE_FLOOR)
        };
        if v * h > dmax {
            h = dmax / v;
        }
    }
    let far = st.clearance.skipped_bound();
    if far.is_finite() {
        let dmax = (DISTANCE_FRACTION * far).max(DISTANCE_FLOOR);
        if vmax * h > dmax {
            h = dmax / vmax;
        }
    }
    // never leave a sliver of the interval for a following substep
    Ok((if h > 0.9 * st.left { st.left } else { h }, vmax))
}

/// The largest speed bound (m/s) of the backbone at the end q of a substep of length h
/// (whose kinematics `kin` holds) for the substep's mean rate (q − q_start)/h: with the bound
/// at its start for q̇ = k1 (by which its length was chosen), the speed the clearance
/// certificate of the substep assumes ([`super::record::certified_clearance`]).
fn end_speed(pb: &Problem, q: &[f64], h: f64, kin: &Kinematics, rk: &mut Rk4) -> f64 {
    if h <= 0.0 {
        return 0.0;
    }
    for ((r, &a), &b) in rk.qs.iter_mut().zip(q).zip(&rk.start) {
        *r = (a - b) / h;
    }
    segment_speed_bounds(pb.robot, q, &rk.qs, pb.options.coords, kin, &mut rk.speed);
    rk.speed.iter().copied().fold(0.0, f64::max)
}

/// Segments whose speed bounds [`step_length`] keeps on the stack.
const SPEED_STACK: usize = 16;

/// For every segment i, a bound (m/s) on the speed of each of its backbone points under q̇,
/// written to `out[i]`. The segments before i move frame Σi rigidly with the twist
/// (v, ω) = Σ_{c < 2i} J_c q̇_c (`kin.cols`, spatial, in the base frame), those up to i move
/// Σi+1 likewise, so the speeds a = |ṗ(0)| of the segment's base and b = |ṗ(ℓ)| of its end
/// are exact. Along the arc, ∂ṗ/∂σ = Ω(σ) × t(σ) (t the unit tangent, Ω the angular velocity
/// of the backbone frame at σ), and |Ω(σ)| ≤ |ω| + σ|κ̇| (the bend rotates by σκ), so the
/// speed s(σ) = |ṗ(σ)| has |s′| ≤ |ω| + σ|κ̇|; the bound is the largest s allowed by that
/// from both ends ([`speed_from_ends`]). The twist is the actual one, so motions of the
/// segments that cancel (the tip held on its path) are not counted twice, and the speed of
/// the end (held on the path for the last segment) tightens the bound where the base moves
/// faster than the rest of the segment.
pub(crate) fn segment_speed_bounds(
    robot: &Robot,
    q: &[f64],
    qdot: &[f64],
    coords: Coordinates,
    kin: &Kinematics,
    out: &mut [f64],
) {
    let mut tw = [0.0; 6];
    let point_speed = |tw: &[f64; 6], p: &Vector3<f64>| {
        let (v, w) = (
            Vector3::new(tw[0], tw[1], tw[2]),
            Vector3::new(tw[3], tw[4], tw[5]),
        );
        ((v + w.cross(p)).norm(), w.norm())
    };
    for (i, seg) in robot.segments().iter().enumerate() {
        let (a, w) = point_speed(&tw, &kin.frames[i].p);
        let (l, rate) = (seg.length(), segment_rate(q, qdot, coords, i));
        for c in [2 * i, 2 * i + 1] {
            for (t, x) in tw.iter_mut().zip(kin.cols[c].iter()) {
                *t += x * qdot[c];
            }
        }
        let (b, _) = point_speed(&tw, &kin.frames[i + 1].p);
        out[i] = speed_from_ends(a, b, w, rate, l);
    }
}

/// The largest speed over σ ∈ [0, ℓ] of a function s with s(0) = a, s(ℓ) = b and
/// |s′(σ)| ≤ w + r σ: the crossing of the two envelopes a + wσ + rσ²/2 (from the base) and
/// b + w(ℓ − σ) + r(ℓ² − σ²)/2 (from the end).
fn speed_from_ends(a: f64, b: f64, w: f64, r: f64, l: f64) -> f64 {
    // r σ² + 2w σ + c = 0 with c = a − b − wℓ − rℓ²/2 ≤ 0 (b is within a's envelope)
    let c = (a - b - w * l - 0.5 * r * l * l).min(0.0);
    let den = w + (w * w - r * c).sqrt();
    let sigma = if den > 0.0 {
        (-c / den).clamp(0.0, l)
    } else {
        0.0
    };
    a + w * sigma + 0.5 * r * sigma * sigma
}

/// One RK4 substep: q advanced, or left as it is when a later stage's |q̇| is more than
/// `st.growth` times the first stage's, by which h was chosen (the step is then taken again,
/// shorter by that factor). The workspace holds the kinematics of q on entry and of the
/// last stage on exit. q may come out non-finite.
fn substep<M: StepMethod>(
    pb: &Problem,
    st: &Substep,
    q: &mut [f64],
    method: &mut M,
    ws: &mut DcmWorkspace,
    rk: &mut Rk4,
) -> Result<Outcome> {
    let (robot, opt) = (pb.robot, pb.options);
    let task = pb.reference.task();
    let mut limited = false;
    let mut stage =
        |ws: &mut DcmWorkspace, tau: f64, qx: Option<&[f64]>, out: &mut [f64]| -> Result<()> {
            if let Some(qx) = qx {
                ws.load(robot, qx, opt.coords)?;
            }
            let xd = st.interval.tip_velocity(tau, &ws.tip_pose(), opt.gain);
            let qc = qx.unwrap_or(q);
            method.velocity(
                Stage {
                    robot,
                    coords: opt.coords,
                    q: qc,
                    t: st.t0 + tau,
                    task,
                    tip_velocity: &xd[..task.rows()],
                    obstacles: pb.obstacles,
                    ws,
                },
                out,
            )?;
            limited |= limit_rate(qc, out, opt.coords, opt.max_curvature_rate);
            Ok(())
        };
    let n = q.len();
    let [k1, k2, k3, k4] = &mut rk.k;
    let qs = &mut rk.qs;
    let tau0 = st.tau;
    stage(ws, tau0, None, k1)?;
    let (h, v1) = step_length(pb, q, k1, ws.kinematics(), st)?;
    for c in 0..n {
        qs[c] = q[c] + 0.5 * h * k1[c];
    }
    stage(ws, tau0 + 0.5 * h, Some(qs), k2)?;
    for c in 0..n {
        qs[c] = q[c] + 0.5 * h * k2[c];
    }
    stage(ws, tau0 + 0.5 * h, Some(qs), k3)?;
    for c in 0..n {
        qs[c] = q[c] + h * k3[c];
    }
    stage(ws, tau0 + h, Some(qs), k4)?;
    if let Some(growth) = st.growth {
        let norm2 = |k: &[f64]| k.iter().map(|x| x * x).sum::<f64>();
        let first = norm2(k1);
        let most = norm2(k2).max(norm2(k3)).max(norm2(k4));
        if most > growth * growth * first {
            // at most RETRY_SHRINK times shorter per retry
            let shorter = (h * (first / most).sqrt()).max(h / RETRY_SHRINK);
            if shorter < h {
                return Ok(Retry { h: shorter });
            }
        }
    }
    for c in 0..n {
        q[c] += h / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]);
    }
    Ok(Taken {
        h,
        limited,
        speed: v1,
    })
}
