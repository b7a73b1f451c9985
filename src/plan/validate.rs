//! The planner's options and the checks of its arguments; every error names its argument.

use super::{Alphas, PlanMethod};
use crate::error::{check_finite, Error, Result};
use crate::model::Coordinates;
use crate::whole_arm::DamperOptions;

/// Tuning of [`super::plan_dcm`]: the options every method shares, and the method with its
/// own options ([`MethodOptions`]). `Default` is what `tdcr.plan_dcm` uses when no option is
/// given: method [`PlanMethod::Qp`], the E20 working set (gain 5) and the constants below. Its
/// coordinates are curvature coordinates, the ones the core plans the QP in (`tdcr.plan_dcm`
/// takes (κ, φ) by default and converts). The paper's figures use [`PlanMethod::Paper`]; say so.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanOptions {
    /// Coordinates of q0 and of the returned q (curvature: singularity-free, default).
    pub coords: Coordinates,
    /// Hold the tip orientation of q0 (pose task). Not allowed with a pose path.
    pub hold_orientation: bool,
    /// Closed-loop gain K (1/s).
    pub gain: f64,
    /// Largest tip position error (m) of a successful plan, at every sample; also the largest
    /// distance allowed between the first sample of the path and the tip of q0.
    pub tracking_tolerance: f64,
    /// Largest tip orientation error (rad) of a successful plan when the orientation is a
    /// task (default 0.5° = 0.00873 rad).
    pub orientation_tolerance: f64,
    /// Largest curvature rate |κ̇| of any segment (1/(m·s)), |κ̇| = |(κ̇x, κ̇y)|: a q̇ asking
    /// for more is scaled down (direction kept) and the sample flagged in
    /// `Plan::rate_limited`. +inf disables the bound.
    pub max_curvature_rate: f64,
    /// The planning method and its own options.
    pub method: MethodOptions,
}

/// A planning method with the options only it uses, so that an option of one method cannot
/// be given to another. (`tdcr.PaperOptions`, `tdcr.TaskPriorityOptions` and
/// `tdcr.QPOptions` mirror the variants.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MethodOptions {
    /// Eq (56) with repulsive characteristic points ([`PlanMethod::Paper`]).
    Paper(DcmOptions),
    /// The task-priority form of E18 ([`PlanMethod::TaskPriority`]).
    TaskPriority(DcmOptions),
    /// Whole-arm velocity dampers in a QP ([`PlanMethod::Qp`]).
    Qp(QpOptions),
}

/// Options of the two characteristic-point methods (eq 56 and E18): the repulsion of the
/// points and the damping of the pseudo-inverses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DcmOptions {
    /// Damping d of every pseudo-inverse (E15); > 0 is needed near S6/S7. The planner damps by
    /// default ([`DAMPING`]) because its integration passes near singular configurations; a single
    /// [`crate::dcm::dcm_step`] is exact by default (d = 0).
    pub damping: f64,
    /// Clearance (m) at which the repulsion has unit weight.
    pub margin: f64,
    /// Clearance (m) beyond which an obstacle does not act; must exceed `margin`.
    pub influence: f64,
    /// Repulsive speed v_rep (m/s) at unit weight.
    pub repulsion_speed: f64,
    /// Largest α of `Alphas::Auto`.
    pub alpha_max: f64,
}

/// Options of the whole-arm QP ([`crate::whole_arm`]): its regulariser and its velocity
/// dampers on the obstacles (the limit band and slack weight are the law's defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpOptions {
    /// √λ of the regulariser ½λ|q̇|² (> 0).
    pub damping: f64,
    /// ξ (m/s): the approach speed allowed at `damper_influence`.
    pub approach_speed: f64,
    /// d_i (m): clearance below which an obstacle constrains the motion.
    pub damper_influence: f64,
    /// d_s (m): clearance the dampers keep; < d_i.
    pub damper_safety: f64,
}

/// Default `PlanOptions::gain` (1/s).
pub const GAIN: f64 = 5.0;
/// Default `DcmOptions::damping` (d of the DCM pseudo-inverses) and `QpOptions::damping` (√λ
/// of the QP regulariser).
pub const DAMPING: f64 = 1e-4;
/// Default `DcmOptions::margin` (m).
pub const MARGIN: f64 = 0.01;
/// Default `DcmOptions::influence` (m).
pub const INFLUENCE: f64 = 0.08;
/// Default `DcmOptions::repulsion_speed` (m/s).
pub const REPULSION_SPEED: f64 = 0.1;
/// Default `DcmOptions::alpha_max`.
pub const ALPHA_MAX: f64 = 5.0;
/// Default `PlanOptions::tracking_tolerance` (m).
pub const TRACKING_TOLERANCE: f64 = 1e-3;
/// Default `PlanOptions::orientation_tolerance` (rad): 0.5°.
pub const ORIENTATION_TOLERANCE: f64 = 0.5 * std::f64::consts::PI / 180.0;
/// Default `PlanOptions::max_curvature_rate` (1/(m·s)): 100 1/(m·s) bends a 0.1 m segment by
/// 10 rad/s, far above what the paper's figures use (≤ 3.1 1/(m·s)), so it only stops the
/// bursts of a near-singular or over-repelled step.
pub const MAX_CURVATURE_RATE: f64 = 100.0;

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            coords: Coordinates::Curvature,
            hold_orientation: false,
            gain: GAIN,
            tracking_tolerance: TRACKING_TOLERANCE,
            orientation_tolerance: ORIENTATION_TOLERANCE,
            max_curvature_rate: MAX_CURVATURE_RATE,
            method: MethodOptions::default(),
        }
    }
}

impl Default for DcmOptions {
    fn default() -> Self {
        Self {
            damping: DAMPING,
            margin: MARGIN,
            influence: INFLUENCE,
            repulsion_speed: REPULSION_SPEED,
            alpha_max: ALPHA_MAX,
        }
    }
}

impl Default for QpOptions {
    fn default() -> Self {
        let d = DamperOptions::default();
        Self {
            damping: DAMPING,
            approach_speed: d.approach_speed,
            damper_influence: d.influence,
            damper_safety: d.safety,
        }
    }
}

impl Default for MethodOptions {
    /// The QP with its default options.
    fn default() -> Self {
        Self::Qp(QpOptions::default())
    }
}

impl From<PlanMethod> for MethodOptions {
    /// The method with its default options.
    fn from(method: PlanMethod) -> Self {
        match method {
            PlanMethod::Paper => Self::Paper(DcmOptions::default()),
            PlanMethod::TaskPriority => Self::TaskPriority(DcmOptions::default()),
            PlanMethod::Qp => Self::Qp(QpOptions::default()),
        }
    }
}

impl MethodOptions {
    /// The method these options belong to.
    pub fn method(&self) -> PlanMethod {
        match self {
            Self::Paper(_) => PlanMethod::Paper,
            Self::TaskPriority(_) => PlanMethod::TaskPriority,
            Self::Qp(_) => PlanMethod::Qp,
        }
    }

    /// Checks the method's options, naming the one at fault.
    pub fn validate(&self) -> Result<()> {
        match self {
            Self::Paper(o) | Self::TaskPriority(o) => o.validate(),
            Self::Qp(o) => o.validate(),
        }
    }
}

impl DcmOptions {
    /// Checks every option (all finite and ≥ 0, `influence` > `margin`).
    pub fn validate(&self) -> Result<()> {
        positive_finite("damping", self.damping, true)?;
        positive_finite("margin", self.margin, true)?;
        positive_finite("repulsion_speed", self.repulsion_speed, true)?;
        positive_finite("alpha_max", self.alpha_max, true)?;
        if !(self.influence.is_finite() && self.influence > self.margin) {
            return Err(Error::Domain {
                arg: "influence",
                reason: format!(
                    "must be finite and > margin = {}, got {}",
                    self.margin, self.influence
                ),
            });
        }
        Ok(())
    }
}

impl QpOptions {
    /// The law's options: these dampers, the regulariser λ = damping², and the law's default
    /// limit band and slack weight.
    pub fn dampers(&self) -> DamperOptions {
        DamperOptions {
            approach_speed: self.approach_speed,
            influence: self.damper_influence,
            safety: self.damper_safety,
            regularization: self.damping * self.damping,
            ..DamperOptions::default()
        }
    }

    /// Checks every option (`damping` > 0, the dampers by [`DamperOptions::validate`]).
    pub fn validate(&self) -> Result<()> {
        positive_finite("damping", self.damping, true)?;
        if self.damping <= 0.0 {
            return Err(Error::Domain {
                arg: "damping",
                reason: "must be > 0 for method 'qp' (its QP is regularised by damping²)".into(),
            });
        }
        // λ = damping² is checked above, as `damping` (a damping below 1e-154 squares to 0)
        DamperOptions {
            regularization: DamperOptions::default().regularization,
            ..self.dampers()
        }
        .validate()
    }
}

impl PlanOptions {
    /// The shared options with `method`'s default options.
    pub fn with_method(method: PlanMethod) -> Self {
        Self {
            method: method.into(),
            ..Self::default()
        }
    }

    /// Checks every option and the sampling interval `dt`.
    pub fn validate(&self, dt: f64) -> Result<()> {
        positive_finite("dt", dt, false)?;
        positive_finite("gain", self.gain, true)?;
        positive_finite("tracking_tolerance", self.tracking_tolerance, false)?;
        positive_finite("orientation_tolerance", self.orientation_tolerance, false)?;
        if self.max_curvature_rate.is_nan() || self.max_curvature_rate <= 0.0 {
            return Err(Error::Domain {
                arg: "max_curvature_rate",
                reason: format!(
                    "must be > 0 (1/(m·s); +inf for no bound), got {}",
                    self.max_curvature_rate
                ),
            });
        }
        self.method.validate()?;
        if self.method.method() == PlanMethod::Qp && self.coords != Coordinates::Curvature {
            return Err(Error::Domain {
                arg: "coordinates",
                reason: "method 'qp' plans in curvature coordinates".into(),
            });
        }
        Ok(())
    }
}

pub(crate) fn positive_finite(arg: &'static str, x: f64, allow_zero: bool) -> Result<()> {
    let ok = x.is_finite() && (x > 0.0 || (allow_zero && x == 0.0));
    if ok {
        Ok(())
    } else {
        Err(Error::Domain {
            arg,
            reason: format!(
                "must be finite and {} 0, got {x}",
                if allow_zero { "≥" } else { ">" }
            ),
        })
    }
}

/// Characteristic points are distinct frame indices 1..=m−1.
pub(crate) fn check_points(points: &[usize], m: usize) -> Result<()> {
    for (idx, &k) in points.iter().enumerate() {
        if k == 0 || k >= m {
            return Err(Error::Domain {
                arg: "points",
                reason: format!(
                    "characteristic points are frame indices 1..={} (origins of Σ1 … Σ(m−1)), \
                     got {k}",
                    m.saturating_sub(1)
                ),
            });
        }
        if points[..idx].contains(&k) {
            return Err(Error::Domain {
                arg: "points",
                reason: format!("frame {k} is listed twice"),
            });
        }
    }
    Ok(())
}

/// Fixed α: one per point; a schedule: T × s.
pub(crate) fn check_alphas(alphas: Alphas, s: usize, t_len: usize) -> Result<()> {
    match alphas {
        Alphas::Auto => {}
        Alphas::Fixed(a) => {
            if a.len() != s {
                return Err(Error::Shape {
                    arg: "alphas",
                    expected: format!("({s},)"),
                    got: format!("({},)", a.len()),
                });
            }
            check_finite("alphas", a)?;
        }
        Alphas::Schedule(a) => {
            if a.len() != s * t_len {
                return Err(Error::Shape {
                    arg: "alphas",
                    expected: format!("({t_len}, {s})"),
                    got: format!("{} values", a.len()),
                });
            }
            check_finite("alphas", a)?;
        }
    }
    Ok(())
}
