//! The recorded plan, written at the path's samples, and its verdict over the whole motion.
//!
//! A plan succeeds only if, at every sample and at the end of every integration substep
//! between samples, (1) the whole backbone's clearance is > 0 (exact, on the arcs), and
//! between two substep ends it is certified > 0 by the speed bound of the backbone
//! ([`certified_clearance`]), (2) no curvature or stroke limit was saturated, (3) the tip is
//! within `tracking_tolerance` of the path interpolated at that time, (4) within
//! `orientation_tolerance` of the orientation when that is a task, (5) the method reported no
//! shortfall, and (6) the integration stayed within its substep budget. Otherwise `reason`
//! names the first failing check at the first failing time, with where and when (an
//! uncertified substep only if nothing else fails: it is a near contact, which a collision
//! usually follows); a tracking loss whose target IK cannot reach either is reported as the
//! path leaving the reachable workspace ([`super::reach`]).

use super::constraints::Saturation;
use super::path::{Interval, TipReference};
use crate::clearance::ClearanceTable;
use crate::dcm::DcmWorkspace;
use crate::error::Result;
use crate::model::{Coordinates, Reference};
use crate::obstacles::Obstacle;
use crate::robot::Robot;

/// A planned motion; every per-step array has T rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Number of samples T.
    pub n_steps: usize,
    /// 2m, n_tendons and the number of characteristic points s.
    pub n_config: usize,
    pub n_tendons: usize,
    pub n_points: usize,
    /// t_i = i·dt (s).
    pub t: Vec<f64>,
    /// T × 2m configurations in `PlanOptions::coords`.
    pub q: Vec<f64>,
    /// T × n_tendons base-referenced tendon lengths (m).
    pub tendon_lengths: Vec<f64>,
    /// |x_d − p| per step (m).
    pub tip_position_error: Vec<f64>,
    /// Angle of R_d Rᵀ per step (rad); NaN for a position task (orientation free).
    pub tip_orientation_error: Vec<f64>,
    /// Smallest clearance over obstacles and the whole backbone per step (m; +inf without
    /// obstacles).
    pub clearance: Vec<f64>,
    /// T × s scale factors used in the step starting at each sample (0: inactive); the last
    /// row is what the last sample would use.
    pub alphas: Vec<f64>,
    /// Whether any clearance was < 0.
    pub collided: bool,
    /// T × m: segment saturated in the step reaching each sample.
    pub clipped: Vec<bool>,
    /// Number of saturations (true entries of `clipped`).
    pub clip_count: usize,
    /// Integration substeps of the interval starting at each sample (0 for the last).
    pub substeps: Vec<usize>,
    /// Whether q̇ was scaled down to `max_curvature_rate` in the step reaching each sample.
    pub rate_limited: Vec<bool>,
    /// The largest tip position error over the whole motion (every substep end, against the
    /// path interpolated there; m), and the time it occurs (s).
    pub worst_tip_position_error: f64,
    pub worst_tip_position_error_time: f64,
    /// The largest tip orientation error over the whole motion (rad; NaN for a position task),
    /// and the time it occurs (s; NaN for a position task).
    pub worst_tip_orientation_error: f64,
    pub worst_tip_orientation_error_time: f64,
    /// The smallest exact clearance over the whole motion (every substep end; m, +inf without
    /// obstacles), and the time it occurs (s; NaN without obstacles).
    pub worst_clearance: f64,
    pub worst_clearance_time: f64,
    /// A lower bound of the clearance over the whole continuous motion, certified between
    /// substep ends by the backbone's speed bound (m; +inf without obstacles), and the start
    /// time of the substep where it is least (s; NaN without obstacles).
    pub clearance_bound: f64,
    pub clearance_bound_time: f64,
    /// The tolerances the plan was judged with (m, rad).
    pub tracking_tolerance: f64,
    pub orientation_tolerance: f64,
    /// Whether the whole motion passed every check (see the module documentation).
    pub success: bool,
    /// What failed first, where and when; a summary on success.
    pub reason: String,
}

impl Plan {
    pub fn max_tip_position_error(&self) -> f64 {
        self.tip_position_error.iter().cloned().fold(0.0, f64::max)
    }
    /// Max orientation error (rad), NaN for a position task.
    pub fn max_tip_orientation_error(&self) -> f64 {
        self.tip_orientation_error
            .iter()
            .cloned()
            .fold(f64::NAN, f64::max)
    }
    pub fn min_clearance(&self) -> f64 {
        self.clearance.iter().cloned().fold(f64::INFINITY, f64::min)
    }
}

/// Writes the samples of a plan and judges each as it is written.
pub(crate) struct Recorder<'a> {
    pub plan: Plan,
    robot: &'a Robot,
    coords: Coordinates,
    reference: &'a TipReference,
    obstacles: &'a [Obstacle],
    /// The distance within which the method's wanted pairs are evaluated exactly (m).
    pub influence: f64,
    tolerance: f64,
    /// First failure, the plan's reason.
    failure: Option<String>,
    /// The first substep whose clearance is not certified although both its ends are clear:
    /// the reason if nothing else fails (a near contact that a collision usually follows).
    uncertified: Option<String>,
    /// The first tracking loss (judged in [`Self::finish`]: within reach or not).
    loss: Option<TrackingLoss>,
    /// Failures of the substep under way, judged at its end.
    pending_clip: Option<String>,
    pending_shortfall: Option<String>,
    /// The exact clearance at the start of the substep under way (+inf: none yet).
    last_clearance: f64,
    last_time: f64,
    /// The distance v̄·h the backbone may travel in the substep under way (m).
    pending_travel: Option<f64>,
}

/// Where tracking was first lost: the time, the configuration and the tip's target there.
struct TrackingLoss {
    t: f64,
    q: Vec<f64>,
    target: nalgebra::Vector3<f64>,
    error: f64,
}

/// A lower bound of the clearance over a substep from the exact clearances `a` at its start
/// and `b` at its end, when no backbone point moves farther than `travel` (m) during it: the
/// clearance c(τ) changes at most at the speed bound, so min c ≥ (a + b − travel)/2 (the
/// crossing of the two cones from the ends).
pub(crate) fn certified_clearance(a: f64, b: f64, travel: f64) -> f64 {
    a.min(b).min(0.5 * (a + b - travel))
}

impl<'a> Recorder<'a> {
    pub fn new(
        robot: &'a Robot,
        coords: Coordinates,
        reference: &'a TipReference,
        obstacles: &'a [Obstacle],
        options: &super::PlanOptions,
        n_points: usize,
    ) -> Self {
        let t_len = reference.len();
        let (m, n, nt) = (robot.n_segments(), robot.n_config(), robot.n_tendons());
        let plan = Plan {
            n_steps: t_len,
            n_config: n,
            n_tendons: nt,
            n_points,
            t: (0..t_len).map(|i| i as f64 * reference.dt).collect(),
            q: vec![0.0; t_len * n],
            tendon_lengths: vec![0.0; t_len * nt],
            tip_position_error: vec![0.0; t_len],
            tip_orientation_error: vec![f64::NAN; t_len],
            clearance: vec![f64::INFINITY; t_len],
            alphas: vec![0.0; t_len * n_points],
            collided: false,
            clipped: vec![false; t_len * m],
            clip_count: 0,
            substeps: vec![0; t_len],
            rate_limited: vec![false; t_len],
            worst_tip_position_error: 0.0,
            worst_tip_position_error_time: 0.0,
            worst_tip_orientation_error: f64::NAN,
            worst_tip_orientation_error_time: f64::NAN,
            worst_clearance: f64::INFINITY,
            worst_clearance_time: f64::NAN,
            clearance_bound: f64::INFINITY,
            clearance_bound_time: f64::NAN,
            tracking_tolerance: options.tracking_tolerance,
            orientation_tolerance: options.orientation_tolerance,
            success: false,
            reason: String::new(),
        };
        Self {
            plan,
            robot,
            coords,
            reference,
            obstacles,
            // the method's influence distance, set by the integrator
            influence: f64::INFINITY,
            tolerance: options.tracking_tolerance,
            failure: None,
            uncertified: None,
            loss: None,
            pending_clip: None,
            pending_shortfall: None,
            last_clearance: f64::INFINITY,
            last_time: 0.0,
            pending_travel: None,
        }
    }

    /// Records sample i at q, whose kinematics `ws` holds, refreshes `table` at q, and judges
    /// the sample.
    pub fn sample(
        &mut self,
        i: usize,
        q: &[f64],
        ws: &DcmWorkspace,
        table: &mut ClearanceTable,
        wanted: &[bool],
    ) -> Result<()> {
        let (n, nt) = (self.plan.n_config, self.plan.n_tendons);
        let plan = &mut self.plan;
        plan.q[i * n..(i + 1) * n].copy_from_slice(q);
        let (e, a) = self.reference.errors(i, &ws.tip_pose());
        plan.tip_position_error[i] = e;
        plan.tip_orientation_error[i] = a;
        let c = table.update(
            self.robot,
            q,
            self.coords,
            ws.frames(),
            self.obstacles,
            self.influence,
            wanted,
        );
        plan.clearance[i] = c;
        self.robot.tendon_lengths_into(
            q,
            self.coords,
            Reference::Base,
            &mut plan.tendon_lengths[i * nt..(i + 1) * nt],
        )?;
        let t = self.plan.t[i];
        let target = self.reference.p[i];
        self.check(t, e, a, c, table, q, &target);
        Ok(())
    }

    /// Judges the end of a substep between samples, at time `t`, τ into `interval`: q, whose
    /// kinematics `ws` holds, against the path interpolated there, and `table`, updated at q.
    #[allow(clippy::too_many_arguments)]
    pub fn substep_end(
        &mut self,
        t: f64,
        interval: &Interval,
        tau: f64,
        q: &[f64],
        ws: &DcmWorkspace,
        table: &ClearanceTable,
        c: f64,
    ) {
        let (e, a) = interval.errors(tau, &ws.tip_pose());
        self.check(t, e, a, c, table, q, &interval.position(tau));
    }

    /// The substep just taken may move no backbone point farther than `travel` (m).
    pub fn travel(&mut self, travel: f64) {
        self.pending_travel = Some(travel);
    }

    /// The integration ran out of its budget of `budget` substeps at time `t`.
    pub fn exhausted(&mut self, t: f64, budget: usize) {
        self.failure.get_or_insert_with(|| {
            format!(
                "the integration reached its budget of {budget} substeps at t = {t:.3} s (the \
                 substep bounds of the motion ask for more: a long, near-singular or \
                 near-contact motion); the rest of the plan is not integrated (q is held from \
                 there)"
            )
        });
    }

    /// The checks at time t, in the order of the module documentation: tip errors (e, a),
    /// exact clearance c with its table, at q, whose tip target is `target`.
    #[allow(clippy::too_many_arguments)]
    fn check(
        &mut self,
        t: f64,
        e: f64,
        a: f64,
        c: f64,
        table: &ClearanceTable,
        q: &[f64],
        target: &nalgebra::Vector3<f64>,
    ) {
        let clip = self.pending_clip.take();
        let shortfall = self.pending_shortfall.take();
        let (t_start, c_start) = (self.last_time, self.last_clearance);
        let bound = match self.pending_travel.take() {
            Some(travel) if c.is_finite() => certified_clearance(c_start, c, travel),
            _ => c,
        };
        (self.last_time, self.last_clearance) = (t, c);
        let p = &mut self.plan;
        if c < 0.0 {
            p.collided = true;
        }
        // a NaN error is the worst
        if e > p.worst_tip_position_error || (e.is_nan() && !p.worst_tip_position_error.is_nan()) {
            (p.worst_tip_position_error, p.worst_tip_position_error_time) = (e, t);
        }
        if !a.is_nan()
            && (p.worst_tip_orientation_error.is_nan() || a > p.worst_tip_orientation_error)
        {
            (
                p.worst_tip_orientation_error,
                p.worst_tip_orientation_error_time,
            ) = (a, t);
        }
        if c < p.worst_clearance || (c.is_nan() && !p.worst_clearance.is_nan()) {
            (p.worst_clearance, p.worst_clearance_time) = (c, t);
        }
        if bound < p.clearance_bound {
            p.clearance_bound = bound;
            p.clearance_bound_time = if bound < c { t_start } else { t };
        }
        if self.failure.is_some() {
            return;
        }
        if !within(1e-300, bound) && c > 0.0 && self.uncertified.is_none() {
            self.uncertified = Some(format!(
                "clearance not certified between t = {t_start:.3} s and t = {t:.3} s: the \
                 backbone's speed bound allows {} of clearance there (exact {} and {} at the \
                 ends)",
                length(bound),
                length(c_start),
                length(c)
            ));
        }
        let p = &self.plan;
        let fail = if let Some((o, c)) = table.nearest().filter(|n| !within(1e-300, n.1.clearance))
        {
            Some(format!(
                "collision with obstacles[{o}] ({}) at t = {t:.3} s, s = {:.3} m (segment {}), \
                 depth {:.2} mm",
                kind(&self.obstacles[*o]),
                c.s,
                c.segment + 1,
                -c.clearance * 1e3
            ))
        } else if let Some(msg) = clip {
            Some(format!("{msg} at t = {t:.3} s"))
        } else if !within(e, p.tracking_tolerance) {
            self.loss = Some(TrackingLoss {
                t,
                q: q.to_vec(),
                target: *target,
                error: e,
            });
            Some(format!(
                "tracking lost at t = {t:.3} s: {} > {} mm",
                length(e),
                short(p.tracking_tolerance * 1e3)
            ))
        } else if !a.is_nan() && !within(a, p.orientation_tolerance) {
            Some(format!(
                "orientation lost at t = {t:.3} s: {:.3}° > {}°",
                a.to_degrees(),
                short(p.orientation_tolerance.to_degrees())
            ))
        } else {
            shortfall.map(|msg| format!("{msg} at t = {t:.3} s"))
        };
        self.failure = fail;
    }

    /// Flags segment `seg` as saturated in the step reaching sample i (counted once per
    /// sample); the first saturation of a substep is a failure at its end.
    pub fn clip(&mut self, i: usize, seg: usize, what: Saturation) {
        let m = self.robot.n_segments();
        let flag = &mut self.plan.clipped[i * m + seg];
        if !*flag {
            *flag = true;
            self.plan.clip_count += 1;
        }
        if self.pending_clip.is_none() {
            self.pending_clip = Some(match what {
                Saturation::Curvature { kappa, limit } => format!(
                    "curvature limit of segment {} reached (|κ| = {kappa:.3} 1/m clipped to \
                     {limit:.3} 1/m)",
                    seg + 1
                ),
                Saturation::Stroke => format!(
                    "stroke limit of segment {} reached (its tendons clipped to their range)",
                    seg + 1
                ),
            });
        }
    }

    /// A shortfall reported by the method in the substep under way.
    pub fn shortfall(&mut self, msg: String) {
        self.pending_shortfall.get_or_insert(msg);
    }

    /// The α row of sample i.
    pub fn alphas(&mut self, i: usize, alphas: &[f64]) {
        let s = self.plan.n_points;
        if s > 0 {
            self.plan.alphas[i * s..(i + 1) * s].copy_from_slice(alphas);
        }
    }

    /// The plan, with its verdict.
    pub fn finish(mut self) -> Plan {
        if let (Some(loss), true) = (&self.loss, self.failure.is_some()) {
            let leaves = super::reach::diagnose(
                self.robot,
                self.coords,
                self.reference,
                &loss.q,
                loss.t,
                &loss.target,
                loss.error,
                self.tolerance,
            );
            if let Some(msg) = leaves {
                self.failure = Some(msg);
            }
        }
        let p = &mut self.plan;
        match self.failure.take().or(self.uncertified.take()) {
            Some(mut reason) => {
                if reason.starts_with("collision") {
                    reason += &format!(
                        " (deepest {:.2} mm, at t = {:.3} s)",
                        -p.worst_clearance * 1e3,
                        p.worst_clearance_time
                    );
                }
                p.success = false;
                p.reason = reason;
            }
            None => {
                p.success = true;
                let ori = if p.tip_orientation_error.iter().all(|a| a.is_nan()) {
                    String::new()
                } else {
                    format!(
                        " and {}° of the orientation",
                        p.orientation_tolerance.to_degrees()
                    )
                };
                let clear = if p.clearance_bound.is_finite() {
                    format!(", clearance ≥ {:.2} mm", p.clearance_bound * 1e3)
                } else {
                    String::new()
                };
                p.reason = format!(
                    "all {} samples within {} mm of the path{ori}, and every substep between \
                     them{clear}, no limit reached",
                    p.n_steps,
                    short(p.tracking_tolerance * 1e3)
                );
            }
        }
        self.plan
    }
}

/// x ≤ tol, false for NaN (a NaN error or clearance always fails).
#[inline]
pub(crate) fn within(x: f64, tol: f64) -> bool {
    x <= tol
}

/// A distance (m) for a message: in mm, with an exponent when tiny or huge.
pub(crate) fn length(x: f64) -> String {
    let mm = x * 1e3;
    if mm.abs() >= 1e6 {
        format!("{x:.3e} m")
    } else if mm.abs() >= 1e-3 || mm == 0.0 {
        format!("{mm:.3} mm")
    } else {
        format!("{mm:.3e} mm")
    }
}

/// A tolerance for a message: 6 significant digits at most, no trailing zeros.
pub(crate) fn short(x: f64) -> String {
    let s = format!("{x:.6e}");
    let v: f64 = s.parse().unwrap_or(x);
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e6) {
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
    } else {
        let f = format!("{v:.9}");
        f.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// The Python class name of an obstacle.
fn kind(o: &Obstacle) -> &'static str {
    match o {
        Obstacle::Sphere { .. } => "Sphere",
        Obstacle::Capsule { .. } => "Capsule",
        Obstacle::Box { .. } => "Box",
    }
}
