//! Standard test problems with known optima, for tests, benchmarks and a
//! quick check that a configuration converges: sphere, Rosenbrock, Rastrigin
//! and CEC 2006 G06; and, with two objectives, ZDT1–ZDT3 ([`Zdt`]) and the
//! constrained CONSTR ([`Constr`]), with their true Pareto fronts; and, with
//! measures for the quality-diversity strategies, pyribs's sphere with
//! linear-projection measures ([`ProjectedSphere`]).

use crate::{Bound, Evaluation, Problem};

/// `f(x) = Σ x_i²` on `[-5, 5]^n`; optimum 0 at the origin.
#[derive(Debug, Clone)]
pub struct Sphere {
    bounds: Vec<Bound>,
}

impl Sphere {
    /// The sphere in `dimension` genes.
    #[must_use]
    pub fn new(dimension: usize) -> Self {
        Self {
            bounds: vec![Bound::linear(-5.0, 5.0); dimension],
        }
    }
}

impl Problem for Sphere {
    fn bounds(&self) -> &[Bound] {
        &self.bounds
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        Evaluation::new(x.iter().map(|v| v * v).sum())
    }
}

/// `f(x) = Σ 100 (x_{i+1} - x_i²)² + (1 - x_i)²` on `[-5, 10]^n`; optimum 0
/// at `(1, …, 1)`.
#[derive(Debug, Clone)]
pub struct Rosenbrock {
    bounds: Vec<Bound>,
}

impl Rosenbrock {
    /// Rosenbrock's valley in `dimension` genes.
    #[must_use]
    pub fn new(dimension: usize) -> Self {
        Self {
            bounds: vec![Bound::linear(-5.0, 10.0); dimension],
        }
    }
}

impl Problem for Rosenbrock {
    fn bounds(&self) -> &[Bound] {
        &self.bounds
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let cost = x
            .windows(2)
            .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
            .sum();
        Evaluation::new(cost)
    }
}

/// `f(x) = 10 n + Σ x_i² - 10 cos(2π x_i)` on `[-5.12, 5.12]^n`; optimum 0 at
/// the origin, about `10^n` local minima.
#[derive(Debug, Clone)]
pub struct Rastrigin {
    bounds: Vec<Bound>,
}

impl Rastrigin {
    /// Rastrigin's function in `dimension` genes.
    #[must_use]
    pub fn new(dimension: usize) -> Self {
        Self {
            bounds: vec![Bound::linear(-5.12, 5.12); dimension],
        }
    }
}

impl Problem for Rastrigin {
    fn bounds(&self) -> &[Bound] {
        &self.bounds
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let tau = core::f64::consts::TAU;
        let cost = 10.0 * x.len() as f64
            + x.iter()
                .map(|v| v * v - 10.0 * (tau * v).cos())
                .sum::<f64>();
        Evaluation::new(cost)
    }
}

/// CEC 2006 problem G06: minimise `(x1 - 10)³ + (x2 - 20)³` subject to
/// `g1 = -(x1 - 5)² - (x2 - 5)² + 100 <= 0` and
/// `g2 = (x1 - 6)² + (x2 - 5)² - 82.81 <= 0`, `13 <= x1 <= 100`,
/// `0 <= x2 <= 100`. Optimum `f* = -6961.81387558015` at
/// `x* = (14.09500000000000064, 0.8429607892154795668)`; the feasible region is
/// a thin crescent and both constraints are active at the optimum.
///
/// The violation is `max(0, g1) + max(0, g2)`.
#[derive(Debug, Clone, Copy, Default)]
pub struct G06;

impl G06 {
    /// The known optimal cost.
    pub const OPTIMUM: f64 = -6_961.813_875_580_15;
    /// The known optimal genome.
    pub const OPTIMUM_X: [f64; 2] = [14.095, 0.842_960_789_215_479_6];
    const BOUNDS: [Bound; 2] = [Bound::linear(13.0, 100.0), Bound::linear(0.0, 100.0)];
}

impl Problem for G06 {
    fn bounds(&self) -> &[Bound] {
        &Self::BOUNDS
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let &[x1, x2, ..] = x else {
            return Evaluation::INVALID;
        };
        let cost = (x1 - 10.0).powi(3) + (x2 - 20.0).powi(3);
        let g1 = -(x1 - 5.0).powi(2) - (x2 - 5.0).powi(2) + 100.0;
        let g2 = (x1 - 6.0).powi(2) + (x2 - 5.0).powi(2) - 82.81;
        Evaluation::constrained(cost, g1.max(0.0) + g2.max(0.0))
    }
}

/// Which of Zitzler, Deb & Thiele's (2000) bi-objective problems a [`Zdt`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ZdtKind {
    /// Convex front `f2 = 1 - sqrt(f1)`.
    Zdt1,
    /// Non-convex front `f2 = 1 - f1²`.
    Zdt2,
    /// Disconnected front: the non-dominated part of
    /// `f2 = 1 - sqrt(f1) - f1 sin(10π f1)`, five pieces.
    Zdt3,
}

/// ZDT1, ZDT2 or ZDT3 on `[0, 1]^n` (30 genes in the literature): minimise
/// `f1 = x1` and `f2 = g h(f1, g)` with `g = 1 + 9 Σ_{i>1} x_i / (n - 1)`;
/// `h = 1 - sqrt(f1/g)` (ZDT1), `1 - (f1/g)²` (ZDT2), or
/// `1 - sqrt(f1/g) - (f1/g) sin(10π f1)` (ZDT3). The Pareto-optimal genomes
/// have `x_i = 0` for `i > 1` (`g = 1`). Unconstrained; evaluations are
/// [`Evaluation::multi`] with violation 0.
#[derive(Debug, Clone)]
pub struct Zdt {
    kind: ZdtKind,
    bounds: Vec<Bound>,
}

impl Zdt {
    /// The problem in `dimension` genes (`>= 2` for a meaningful `g`).
    #[must_use]
    pub fn new(kind: ZdtKind, dimension: usize) -> Self {
        Self {
            kind,
            bounds: vec![Bound::linear(0.0, 1.0); dimension],
        }
    }

    /// ZDT1 in 30 genes.
    #[must_use]
    pub fn zdt1() -> Self {
        Self::new(ZdtKind::Zdt1, 30)
    }

    /// ZDT2 in 30 genes.
    #[must_use]
    pub fn zdt2() -> Self {
        Self::new(ZdtKind::Zdt2, 30)
    }

    /// ZDT3 in 30 genes.
    #[must_use]
    pub fn zdt3() -> Self {
        Self::new(ZdtKind::Zdt3, 30)
    }

    /// Which ZDT problem this is.
    #[must_use]
    pub fn kind(&self) -> ZdtKind {
        self.kind
    }

    fn h(&self, f1: f64, g: f64) -> f64 {
        let r = f1 / g;
        match self.kind {
            ZdtKind::Zdt1 => 1.0 - r.sqrt(),
            ZdtKind::Zdt2 => 1.0 - r * r,
            ZdtKind::Zdt3 => 1.0 - r.sqrt() - r * libm::sin(10.0 * core::f64::consts::PI * f1),
        }
    }

    /// The true Pareto front sampled at `points` values of `f1` evenly spaced
    /// in `[0, 1]` (`g = 1`), as `[f1, f2]`; for ZDT3 only the non-dominated
    /// samples (the five pieces), so fewer than `points`.
    #[must_use]
    pub fn pareto_front(&self, points: usize) -> Vec<[f64; 2]> {
        let step = 1.0 / (points.max(2) - 1) as f64;
        let curve: Vec<[f64; 2]> = (0..points)
            .map(|k| {
                let f1 = k as f64 * step;
                [f1, self.h(f1, 1.0)]
            })
            .collect();
        match self.kind {
            ZdtKind::Zdt1 | ZdtKind::Zdt2 => curve,
            ZdtKind::Zdt3 => crate::pareto::non_dominated(&curve),
        }
    }
}

impl Problem for Zdt {
    fn bounds(&self) -> &[Bound] {
        &self.bounds
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let Some((&f1, rest)) = x.split_first() else {
            return Evaluation::INVALID;
        };
        let g = if rest.is_empty() {
            1.0
        } else {
            1.0 + 9.0 * rest.iter().sum::<f64>() / rest.len() as f64
        };
        Evaluation::multi([f1, g * self.h(f1, g)], 0.0)
    }
}

/// CONSTR (Deb 2001, *Multi-Objective Optimization Using Evolutionary
/// Algorithms*): minimise `f1 = x1` and `f2 = (1 + x2) / x1` subject to
/// `g1 = 6 - (x2 + 9 x1) <= 0` and `g2 = 1 - (9 x1 - x2) <= 0`, with
/// `0.1 <= x1 <= 1`, `0 <= x2 <= 5`. The violation is `max(0, g1) + max(0, g2)`.
///
/// The Pareto front has two parts: on the constraint `g1 = 0`
/// (`x2 = 6 - 9 x1`, `f2 = 7 / f1 - 9`) for `7/18 <= f1 <= 2/3`, then on the
/// bound `x2 = 0` (`f2 = 1 / f1`) for `2/3 <= f1 <= 1`. Unconstrained, the
/// front would be `x2 = 0` over all of `[0.1, 1]`, so a search that ignores
/// the constraints ends on infeasible points.
#[derive(Debug, Clone, Copy, Default)]
pub struct Constr;

impl Constr {
    const BOUNDS: [Bound; 2] = [Bound::linear(0.1, 1.0), Bound::linear(0.0, 5.0)];

    /// The true Pareto front sampled at `points` values of `f1` evenly spaced
    /// in `[7/18, 1]`, as `[f1, f2]`.
    #[must_use]
    pub fn pareto_front(points: usize) -> Vec<[f64; 2]> {
        let (lo, hi) = (7.0 / 18.0, 1.0);
        let step = (hi - lo) / (points.max(2) - 1) as f64;
        (0..points)
            .map(|k| {
                let f1 = lo + k as f64 * step;
                let f2 = if f1 <= 2.0 / 3.0 {
                    7.0 / f1 - 9.0
                } else {
                    1.0 / f1
                };
                [f1, f2]
            })
            .collect()
    }
}

impl Problem for Constr {
    fn bounds(&self) -> &[Bound] {
        &Self::BOUNDS
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let &[x1, x2, ..] = x else {
            return Evaluation::INVALID;
        };
        let g1 = 6.0 - (x2 + 9.0 * x1);
        let g2 = 1.0 - (9.0 * x1 - x2);
        Evaluation::multi([x1, (1.0 + x2) / x1], g1.max(0.0) + g2.max(0.0))
    }
}

/// pyribs's standard quality-diversity test problem: the sphere
/// `Σ (x_i − 2.048)²` (its optimum shifted to `0.4 × 5.12`) on
/// `[-5.12, 5.12]^n`, with two measures, the sums of the first and of the
/// second half of the genes (the "linear projection"). The optimum sits at
/// one point of the measure space; every cell has its own best genome, and
/// the cells far from the centre are reached by few random genomes (a sum of
/// `n / 2` uniform genes concentrates near 0).
///
/// An optional constraint (`with_constraint`) makes genomes whose first gene
/// exceeds 4 infeasible, to check that they never enter an archive.
#[derive(Debug, Clone)]
pub struct ProjectedSphere {
    bounds: Vec<Bound>,
    constrained: bool,
}

impl ProjectedSphere {
    /// The shift of the optimum, `0.4 × 5.12`.
    pub const SHIFT: f64 = 0.4 * 5.12;

    /// The problem in `dimension` genes (even, `>= 2`, for two equal halves;
    /// an odd last gene joins the second half).
    #[must_use]
    pub fn new(dimension: usize) -> Self {
        Self {
            bounds: vec![Bound::linear(-5.12, 5.12); dimension],
            constrained: false,
        }
    }

    /// The same problem with the constraint `x_0 <= 4`.
    #[must_use]
    pub fn with_constraint(mut self) -> Self {
        self.constrained = true;
        self
    }

    /// The range of each measure, `[-5.12 h, 5.12 h]` for a half of `h`
    /// genes (the first half's, the smaller one for an odd dimension).
    #[must_use]
    pub fn measure_ranges(&self) -> Vec<[f64; 2]> {
        let n = self.bounds.len();
        [n / 2, n - n / 2]
            .iter()
            .map(|&h| [-5.12 * h as f64, 5.12 * h as f64])
            .collect()
    }

    /// The highest cost any genome can have, `n (5.12 + 2.048)²`: the QD
    /// offset that makes every elite's term positive.
    #[must_use]
    pub fn worst_cost(&self) -> f64 {
        self.bounds.len() as f64 * (5.12 + Self::SHIFT) * (5.12 + Self::SHIFT)
    }
}

impl Problem for ProjectedSphere {
    fn bounds(&self) -> &[Bound] {
        &self.bounds
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        let cost = x
            .iter()
            .map(|v| (v - Self::SHIFT) * (v - Self::SHIFT))
            .sum();
        let half = x.len() / 2;
        let first = x[..half].iter().sum();
        let second = x[half..].iter().sum();
        let violation = if self.constrained {
            (x[0] - 4.0).max(0.0)
        } else {
            0.0
        };
        Evaluation::constrained(cost, violation).with_measures([first, second])
    }
}
