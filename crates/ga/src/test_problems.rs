//! Standard test problems with known optima, for tests, benchmarks and a
//! quick check that a configuration converges: sphere, Rosenbrock, Rastrigin
//! and CEC 2006 G06.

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
