//! The time loop: integration of q̇ = method(q, t) by classical RK4, sample interval by
//! sample interval, with the limits enforced after every step and the plan recorded at the
//! path's samples.

use super::clearance::ClearanceTable;
use super::constraints::Limits;
use super::method::{Stage, StepMethod, StepStart};
use super::path::{Interval, TipReference};
use super::record::{Plan, Recorder};
use super::validate::PlanOptions;
use crate::dcm::DcmWorkspace;
use crate::error::{Error, Result};
use crate::obstacles::Obstacle;
use crate::robot::Robot;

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
}

impl Rk4 {
    fn new(n: usize) -> Self {
        Self {
            k: std::array::from_fn(|_| vec![0.0; n]),
            qs: vec![0.0; n],
        }
    }
}

/// Runs the plan from q0 (whose kinematics `ws` holds) and returns it unjudged.
pub(crate) fn run<M: StepMethod>(
    pb: &Problem,
    q0: &[f64],
    method: &mut M,
    ws: &mut DcmWorkspace,
) -> Result<Plan> {
    let robot = pb.robot;
    let opt = pb.options;
    let t_len = pb.reference.len();
    let mut rec = Recorder::new(
        robot,
        opt.coords,
        pb.reference,
        pb.obstacles,
        opt.influence,
        method.alphas().len(),
    );
    let mut table = ClearanceTable::new(robot.n_segments(), pb.obstacles.len());
    let mut q = q0.to_vec();
    let mut rk = Rk4::new(q.len());
    rec.sample(0, &q, ws, &mut table, method.wanted_segments())?;
    for i in 0..t_len - 1 {
        let interval = pb.reference.interval(i);
        let h = pb.reference.dt;
        let t0 = i as f64 * h;
        method.begin_step(&StepStart {
            robot,
            coords: opt.coords,
            q: &q,
            t: t0,
            interval: i,
            frames: ws.frames(),
            obstacles: pb.obstacles,
            clearance: &table,
        })?;
        rec.alphas(i, method.alphas());
        substep(pb, &interval, 0.0, h, t0, &mut q, method, ws, &mut rk)?;
        if let Some(j) = q.iter().position(|x| !x.is_finite()) {
            return Err(Error::Singular {
                arg: "damping",
                reason: format!(
                    "the integration diverged at step {i} (q[{j}] = {}); increase damping",
                    q[j]
                ),
            });
        }
        pb.limits
            .saturate(robot, &mut q, opt.coords, |seg, _| rec.clip(i + 1, seg))?;
        ws.load(robot, &q, opt.coords)?;
        rec.sample(i + 1, &q, ws, &mut table, method.wanted_segments())?;
    }
    // the last sample starts no step: repeat the final α
    let s = rec.plan.n_points;
    if t_len >= 2 && s > 0 {
        let (a, b) = rec.plan.alphas.split_at_mut((t_len - 1) * s);
        b.copy_from_slice(&a[(t_len - 2) * s..]);
    }
    Ok(rec.plan)
}

/// One RK4 step of length h from τ0 into the interval (time t0 + τ0); the workspace holds
/// the kinematics of q on entry and of the last stage on exit. q may come out non-finite.
#[allow(clippy::too_many_arguments)]
fn substep<M: StepMethod>(
    pb: &Problem,
    interval: &Interval,
    tau0: f64,
    h: f64,
    t0: f64,
    q: &mut [f64],
    method: &mut M,
    ws: &mut DcmWorkspace,
    rk: &mut Rk4,
) -> Result<()> {
    let robot = pb.robot;
    let opt = pb.options;
    let task = pb.reference.task();
    let mut stage = |tau: f64, qx: Option<&[f64]>, out: &mut [f64]| -> Result<()> {
        if let Some(qx) = qx {
            ws.load(robot, qx, opt.coords)?;
        }
        let xd = interval.tip_velocity(tau, &ws.tip_pose(), opt.gain);
        method.velocity(
            Stage {
                robot,
                coords: opt.coords,
                q: qx.unwrap_or(q),
                t: t0 + tau,
                task,
                tip_velocity: &xd[..task.rows()],
                obstacles: pb.obstacles,
                ws,
            },
            out,
        )
    };
    let n = q.len();
    let [k1, k2, k3, k4] = &mut rk.k;
    let qs = &mut rk.qs;
    stage(tau0, None, k1)?;
    for c in 0..n {
        qs[c] = q[c] + 0.5 * h * k1[c];
    }
    stage(tau0 + 0.5 * h, Some(qs), k2)?;
    for c in 0..n {
        qs[c] = q[c] + 0.5 * h * k2[c];
    }
    stage(tau0 + 0.5 * h, Some(qs), k3)?;
    for c in 0..n {
        qs[c] = q[c] + h * k3[c];
    }
    stage(tau0 + h, Some(qs), k4)?;
    for c in 0..n {
        q[c] += h / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]);
    }
    Ok(())
}
