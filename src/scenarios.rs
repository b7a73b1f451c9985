//! The geometry of the paper's Figs 4–6 and of the robustness scenes, shared by the Rust tests
//! and the Python layer. The paper gives no parameters (ERRATA E20); everything here is our
//! choice, documented per scenario:
//!
//! * robot: segments of ℓ = 0.2 m, tendon radius R = 0.015 m, outer (disk) radius 0.02 m,
//!   three tendons at the eq (18) angles, torsion-free frames (E17);
//! * time law: quintic s(u) = 10u³ − 15u⁴ + 6u⁵ over 10 s, dt = 0.01 s (1001 samples),
//!   closed-loop gain 5, RK4 (E20);
//! * q0 is bent (S6): a straight arm is singular.

use crate::error::Result;
use crate::math::SplitMix64;
use crate::model::{Convention, Coordinates, Segment};
use crate::obstacles::Obstacle;
use crate::plan::{
    plan_dcm, Alphas, DcmOptions, MethodOptions, Plan, PlanMethod, PlanOptions, TipPath,
};
use crate::robot::Robot;
use nalgebra::Vector3;

/// Duration (s) and time step (s) of every scenario.
pub const DURATION: f64 = 10.0;
pub const DT: f64 = 0.01;

/// A complete planning problem.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub name: String,
    pub robot: Robot,
    /// Initial configuration, curvature coordinates [κx1, κy1, …] (1/m).
    pub q0: Vec<f64>,
    /// T × 3 tip positions at t_i = i·dt.
    pub path: Vec<f64>,
    pub dt: f64,
    pub obstacles: Vec<Obstacle>,
    /// Characteristic points (frame indices).
    pub points: Vec<usize>,
    /// `None`: `Alphas::Auto`; `Some(a)`: fixed α per point.
    pub alphas: Option<Vec<f64>>,
    pub options: PlanOptions,
}

impl Scenario {
    /// Runs the planner on the scenario as defined.
    pub fn run(&self) -> Result<Plan> {
        match &self.alphas {
            None => self.run_with(Alphas::Auto),
            Some(a) => self.run_with(Alphas::Fixed(a)),
        }
    }

    /// Runs with other scale factors (e.g. `Alphas::Fixed(&[0.0])` for the no-DCM baseline).
    pub fn run_with(&self, alphas: Alphas) -> Result<Plan> {
        plan_dcm(
            &self.robot,
            &self.q0,
            TipPath::Positions(&self.path),
            self.dt,
            &self.obstacles,
            &self.points,
            alphas,
            &self.options,
        )
    }

    /// Tip position at q0.
    pub fn tip0(&self) -> Vector3<f64> {
        tip(&self.robot, &self.q0)
    }
}

/// The quintic time law s(u), u ∈ [0, 1].
pub fn quintic(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
}

/// The robot of the figures: m segments of 0.2 m, R = 0.015 m, outer radius 0.02 m.
pub fn paper_robot(m: usize) -> Robot {
    let segs = (0..m)
        .map(|_| Segment::new(0.2, 0.015, None, None, Some(0.02), None).expect("valid segment"))
        .collect();
    Robot::new(segs, Convention::TorsionFree).expect("valid robot")
}

fn tip(robot: &Robot, q: &[f64]) -> Vector3<f64> {
    robot.frames(q, Coordinates::Curvature).expect("valid q")[robot.n_segments()].p
}

/// Samples `f(s)` at the quintic time law: T = DURATION/DT + 1 samples, flat T × 3.
pub fn sample_path(f: impl Fn(f64) -> Vector3<f64>) -> Vec<f64> {
    let t = (DURATION / DT).round() as usize + 1;
    (0..t)
        .flat_map(|i| {
            let p = f(quintic(i as f64 / (t - 1) as f64));
            [p[0], p[1], p[2]]
        })
        .collect()
}

/// Straight line from p0 by `delta`.
pub fn line_path(p0: Vector3<f64>, delta: Vector3<f64>) -> Vec<f64> {
    sample_path(|s| p0 + delta * s)
}

/// Full circle through p0 with the given centre offset c (p0 + c is the centre) and the
/// circle's unit normal n (⟂ c).
pub fn circle_path(p0: Vector3<f64>, c: Vector3<f64>, n: Vector3<f64>) -> Vec<f64> {
    let center = p0 + c;
    let a = -c;
    let b = n.cross(&a);
    sample_path(|s| {
        let ang = 2.0 * std::f64::consts::PI * s;
        center + a * ang.cos() + b * ang.sin()
    })
}

/// The bent start of Figs 4 and 5 (curvature coordinates, 1/m): a planar C-curve in the xz
/// plane with a slight out-of-plane twist so that the arm is nowhere singular.
pub fn fig45_q0() -> Vec<f64> {
    vec![1.2, 0.3, 1.2, 0.3, 1.0, 0.2, 0.8, 0.1, 0.6, 0.0]
}

/// Fig 4: 5 segments, the tip moves 0.15 m straight down (−z) from its start in 10 s, no
/// obstacle, position task.
pub fn fig4() -> Scenario {
    let robot = paper_robot(5);
    let q0 = fig45_q0();
    let p0 = tip(&robot, &q0);
    Scenario {
        name: "fig4".into(),
        path: line_path(p0, Vector3::new(0.0, 0.0, -0.15)),
        robot,
        q0,
        dt: DT,
        obstacles: vec![],
        points: vec![],
        alphas: None,
        options: PlanOptions::with_method(PlanMethod::Paper),
    }
}

/// Fig 5: Fig 4's motion with the tip orientation held, a sphere of radius 0.05 m beside
/// segment 2 and one characteristic point at the end of segment 2 (frame Σ2), α automatic.
pub fn fig5() -> Scenario {
    let mut s = fig4();
    s.name = "fig5".into();
    s.obstacles = vec![Obstacle::sphere(FIG5_SPHERE, 0.05).expect("valid sphere")];
    s.points = vec![2];
    s.options.hold_orientation = true;
    // With the orientation held only 4 null-space DOF are left and the arm approaches the
    // sphere steadily: a stronger repulsion than the default 0.1 m/s is needed.
    s.options.method = MethodOptions::Paper(DcmOptions {
        repulsion_speed: FIG56_REPULSION_SPEED,
        ..DcmOptions::default()
    });
    s
}

/// Repulsive speed of Figs 5 and 6 (m/s); the default (0.1 m/s) suits the random scenes,
/// where the sphere starts close and a strong push overshoots.
pub const FIG56_REPULSION_SPEED: f64 = 0.5;

/// Centre of the Fig 5 sphere (m).
pub const FIG5_SPHERE: [f64; 3] = [-0.065, -0.005, 0.30];

/// A plain-data obstacle description (for constants).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObstacleSpec {
    Sphere([f64; 3], f64),
    Capsule([f64; 3], [f64; 3], f64),
}

impl ObstacleSpec {
    pub fn build(&self) -> Obstacle {
        match *self {
            ObstacleSpec::Sphere(c, r) => Obstacle::sphere(c, r),
            ObstacleSpec::Capsule(a, b, r) => Obstacle::capsule(a, b, r),
        }
        .expect("valid obstacle")
    }
}

/// Fig 6 obstacles: sphere A (which the α = 0 motion hits with the distal arm), sphere B on the
/// other side of the gap and a capsule across below the distal segments.
pub const FIG6_OBSTACLES: [ObstacleSpec; 3] = [
    ObstacleSpec::Sphere([0.29, 0.19, 0.83], 0.04),
    ObstacleSpec::Sphere([0.25, -0.03, 0.85], 0.04),
    ObstacleSpec::Capsule([0.40, -0.05, 0.74], [0.40, 0.25, 0.74], 0.02),
];

/// Fig 6: 6 segments, the tip follows a curve (a quarter-circle arc in a tilted plane) while
/// the arm passes through the gap between three obstacles (two spheres and a capsule);
/// characteristic point at the base of the last segment (frame Σ5), orientation held.
pub fn fig6() -> Scenario {
    let robot = paper_robot(6);
    let q0 = vec![0.9, 0.2, 0.9, 0.2, 0.8, 0.1, 0.7, 0.0, 0.6, -0.1, 0.5, -0.1];
    let p0 = tip(&robot, &q0);
    let path = sample_path(|s| {
        let ang = 0.5 * std::f64::consts::PI * s;
        p0 + Vector3::new(-0.12 * (1.0 - ang.cos()), 0.12 * ang.sin(), -0.06 * s)
    });
    Scenario {
        name: "fig6".into(),
        path,
        robot,
        q0,
        dt: DT,
        obstacles: FIG6_OBSTACLES.iter().map(|o| o.build()).collect(),
        points: vec![5],
        alphas: None,
        options: PlanOptions {
            hold_orientation: true,
            method: MethodOptions::Paper(DcmOptions {
                repulsion_speed: FIG56_REPULSION_SPEED,
                ..DcmOptions::default()
            }),
            ..PlanOptions::default()
        },
    }
}

/// A robustness scene: 5 segments from a random bent q0 (|κ| in [0.5, 2] 1/m per segment),
/// the tip following a random straight line (length 5–15 cm) or a full circle (radius 3–5 cm,
/// random plane) through its start, a sphere (radius 3–5 cm) beside the middle of the arm
/// (segment 3) with an initial clearance of 1–4 cm, all interior frames as characteristic
/// points with automatic α, orientation free. Scenes whose path leaves 90 % of the arm's reach
/// or passes within 3 cm of the sphere are redrawn (the path must be feasible).
pub fn random_scene(seed: u64) -> Scenario {
    let robot = paper_robot(5);
    let m = robot.n_segments();
    let mut g = SplitMix64::new(seed);
    loop {
        let q0: Vec<f64> = (0..m)
            .flat_map(|_| {
                let k = g.uniform_in(0.5, 2.0);
                let a = g.uniform_in(0.0, 2.0 * std::f64::consts::PI);
                [k * a.cos(), k * a.sin()]
            })
            .collect();
        let p0 = tip(&robot, &q0);
        let is_line = g.next_u64() % 2 == 0;
        let path = if is_line {
            line_path(p0, g.direction() * g.uniform_in(0.05, 0.15))
        } else {
            let n = g.direction();
            let c = n.cross(&g.direction()).normalize() * g.uniform_in(0.03, 0.05);
            circle_path(p0, c, n)
        };
        let reach = 0.9 * robot.total_length();
        if path
            .chunks_exact(3)
            .any(|p| Vector3::new(p[0], p[1], p[2]).norm() > reach)
        {
            continue;
        }
        // the sphere beside the middle of segment 3
        let frames = robot.frames(&q0, Coordinates::Curvature).expect("valid q0");
        let mid = robot
            .frame_at(
                &q0,
                Coordinates::Curvature,
                crate::robot::Point::ArcLength(2.5 * 0.2),
            )
            .expect("valid point");
        let tangent = mid.r.column(2).into_owned();
        let mut side = g.direction();
        side -= tangent * side.dot(&tangent);
        if side.norm() < 1e-3 {
            continue;
        }
        let side = side.normalize();
        let radius = g.uniform_in(0.03, 0.05);
        let clearance0 = g.uniform_in(0.01, 0.04);
        let center = mid.p + side * (radius + 0.02 + clearance0);
        let sphere = Obstacle::sphere(center.into(), radius).expect("valid sphere");
        let _ = frames;
        let c0 = crate::obstacles::min_clearance(&robot, &q0, Coordinates::Curvature, &[sphere])
            .expect("valid q0")
            .map_or(f64::INFINITY, |c| c.1.clearance);
        if c0 < 0.005 {
            continue;
        }
        if path
            .chunks_exact(3)
            .any(|p| (Vector3::new(p[0], p[1], p[2]) - center).norm() < radius + 0.03)
        {
            continue;
        }
        return Scenario {
            name: format!("random-{seed}-{}", if is_line { "line" } else { "circle" }),
            robot,
            q0,
            path,
            dt: DT,
            obstacles: vec![sphere],
            points: (1..m).collect(),
            alphas: None,
            options: PlanOptions::with_method(PlanMethod::Paper),
        };
    }
}
