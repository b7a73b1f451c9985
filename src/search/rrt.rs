//! RRT-Connect (Kuffner & LaValle 2000): a tree from the start and a tree from every goal
//! configuration grow toward random configurations and toward each other; every edge added
//! is a certified one ([`super::certify`]). The metric is the certificate's displacement
//! bound (m of backbone motion), and the step is `PlanToOptions::step` of it.

use super::certify::{lerp, Certifier, Path};
use super::sampler::{Sampler, SEARCH_STREAM};
use super::state::Checker;
use super::PlanToOptions;
use std::time::Instant;

const ROOT: usize = usize::MAX;

struct Node {
    q: Vec<f64>,
    clear: Vec<f64>,
    parent: usize,
    /// The certified clearance bound of the edge to the parent (+inf at a root).
    bound: f64,
}

struct Tree {
    nodes: Vec<Node>,
}

enum Extend {
    Trapped,
    Advanced(usize),
    Reached(usize),
}

impl Tree {
    fn nearest(&self, cert: &Certifier, q: &[f64]) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (i, n) in self.nodes.iter().enumerate() {
            let d = cert.distance(&n.q, q);
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    /// (configuration, bound of its edge to the parent) from node i back to its root.
    fn to_root(&self, mut i: usize) -> Vec<(Vec<f64>, f64)> {
        let mut out = Vec::new();
        while i != ROOT {
            out.push((self.nodes[i].q.clone(), self.nodes[i].bound));
            i = self.nodes[i].parent;
        }
        out
    }
}

/// The search's state: checks, certificate, sampler and deadline.
pub(crate) struct Search<'c, 'a> {
    pub checker: &'c mut Checker<'a>,
    pub cert: &'c mut Certifier,
    pub opt: &'c PlanToOptions,
    pub deadline: Instant,
    sampler: Sampler,
    /// Nodes of both trees at the end.
    pub nodes: usize,
}

impl<'c, 'a> Search<'c, 'a> {
    pub fn new(
        checker: &'c mut Checker<'a>,
        cert: &'c mut Certifier,
        opt: &'c PlanToOptions,
        deadline: Instant,
    ) -> Self {
        let sampler = Sampler::new(opt.seed, SEARCH_STREAM, &checker.limits);
        Self {
            checker,
            cert,
            opt,
            deadline,
            sampler,
            nodes: 0,
        }
    }

    /// One step of `tree` toward q: from its nearest node, at most `step` of displacement.
    fn extend(&mut self, tree: &mut Tree, q: &[f64]) -> Extend {
        let near = tree.nearest(self.cert, q);
        let from = &tree.nodes[near];
        let d = self.cert.distance(&from.q, q);
        let mut qn = q.to_vec();
        let reached = d <= self.opt.step;
        if !reached {
            lerp(&from.q, q, self.opt.step / d, &mut qn);
        }
        let mut cn = vec![0.0; from.clear.len()];
        if !self.checker.valid(&qn, &mut cn) {
            return Extend::Trapped;
        }
        let (fq, fc) = (from.q.clone(), from.clear.clone());
        let Some(bound) = self.cert.certify_bound(self.checker, &fq, &fc, &qn, &cn) else {
            return Extend::Trapped;
        };
        tree.nodes.push(Node {
            q: qn,
            clear: cn,
            parent: near,
            bound,
        });
        let i = tree.nodes.len() - 1;
        if reached {
            Extend::Reached(i)
        } else {
            Extend::Advanced(i)
        }
    }

    /// Extends `tree` toward q until it reaches it or is trapped.
    fn connect(&mut self, tree: &mut Tree, q: &[f64]) -> Extend {
        loop {
            match self.extend(tree, q) {
                Extend::Advanced(_) if Instant::now() < self.deadline => continue,
                other => return other,
            }
        }
    }

    /// A path of certified edges from q0 (clearances c0) to one of the goals (each with its
    /// clearances), or None by the deadline.
    pub fn run(&mut self, q0: &[f64], c0: &[f64], goals: &[(Vec<f64>, Vec<f64>)]) -> Option<Path> {
        let root = |q: &[f64], c: &[f64]| Node {
            q: q.to_vec(),
            clear: c.to_vec(),
            parent: ROOT,
            bound: f64::INFINITY,
        };
        let mut start = Tree {
            nodes: vec![root(q0, c0)],
        };
        let mut goal = Tree {
            nodes: goals.iter().map(|(q, c)| root(q, c)).collect(),
        };
        let mut q = vec![0.0; q0.len()];
        let mut from_start = true;
        // first, straight toward every goal configuration
        for (k, (g, _)) in goals.iter().enumerate() {
            if Instant::now() >= self.deadline {
                break;
            }
            if let Extend::Reached(i) = self.connect(&mut start, g) {
                self.nodes = start.nodes.len() + goal.nodes.len();
                return Some(join(&start, i, &goal, k));
            }
        }
        let path = loop {
            if Instant::now() >= self.deadline {
                break None;
            }
            self.sampler.config(self.checker.robot, &mut q);
            let (a, b) = if from_start {
                (&mut start, &mut goal)
            } else {
                (&mut goal, &mut start)
            };
            if let Extend::Advanced(i) | Extend::Reached(i) = self.extend(a, &q) {
                let qa = a.nodes[i].q.clone();
                if let Extend::Reached(j) = self.connect(b, &qa) {
                    let (si, gj) = if from_start { (i, j) } else { (j, i) };
                    break Some(join(&start, si, &goal, gj));
                }
            }
            from_start = !from_start;
        };
        self.nodes = start.nodes.len() + goal.nodes.len();
        path
    }
}

/// The path start root → start node si = goal node gj → goal root (the meeting
/// configuration once), with every edge's bound.
fn join(start: &Tree, si: usize, goal: &Tree, gj: usize) -> Path {
    let up: Vec<(Vec<f64>, f64)> = start.to_root(si).into_iter().rev().collect();
    // up[0] is the root; edge k (up[k] → up[k + 1]) is up[k + 1]'s edge to its parent
    let mut bounds: Vec<f64> = up.iter().skip(1).map(|n| n.1).collect();
    let mut q: Vec<Vec<f64>> = up.into_iter().map(|n| n.0).collect();
    let back = goal.to_root(gj);
    for w in back.windows(2) {
        bounds.push(w[0].1);
        q.push(w[1].0.clone());
    }
    Path { q, bounds }
}
