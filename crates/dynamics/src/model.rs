//! The equations of motion in `q = (x_b, θ2, θ3)`: the mass matrix, the bias forces, the
//! foot's kinematics and the energy, over [`Lane`]. Derivation: `docs/dynamics.md`.

use lanes::Lane;

use crate::bench::Bench;

/// The lumped inertial constants of the bench (derived once from a [`Bench`]).
///
/// With the shank angle `φ = θ2 − θ3` (from the downward vertical):
/// `T = ½·m·ẋ² + ½·a·θ̇2² + ½·b·φ̇² + p·cos θ2·ẋ·θ̇2 + s·cos φ·ẋ·φ̇ + L1·s·cos θ3·θ̇2·φ̇` and
/// `V = −g·(p·cos θ2 + s·cos φ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Total moving mass `m` (carriage + thigh + knee servo + shank + foot) (kg).
    pub mass: f64,
    /// `a`: the thigh's and knee servo's inertia about the hip plus the shank and foot's
    /// mass at the knee, `m1·L1²/3 + m_k·L1² + (m2 + m_f)·L1²` (kg·m²).
    pub a: f64,
    /// `b`: the shank's and foot's inertia about the knee,
    /// `m2·L2²/3 + m_f·L2² + (2/5)·m_f·r²` (kg·m²).
    pub b: f64,
    /// `p`: the first moment about the hip of everything below it along the thigh,
    /// `m1·L1/2 + (m_k + m2 + m_f)·L1` (kg·m).
    pub p: f64,
    /// `s`: the first moment of shank and foot about the knee, `m2·L2/2 + m_f·L2` (kg·m).
    pub s: f64,
    /// `L1·s` (kg·m²).
    pub l1s: f64,
    /// Rotor armature on each servo joint (kg·m²).
    pub armature: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
}

impl Inertia {
    /// The constants of `bench`.
    pub fn of(bench: &Bench) -> Self {
        let l = &bench.links;
        let (m1, mk, m2, mf) = (l.thigh_mass, l.knee_mass, l.shank_mass, l.foot_mass);
        let (l1, l2, r) = (l.l1, l.l2, l.foot_radius);
        let below_knee = m2 + mf;
        let s = m2 * l2 / 2.0 + mf * l2;
        Self {
            mass: bench.carriage.mass + m1 + mk + below_knee,
            a: m1 * l1 * l1 / 3.0 + mk * l1 * l1 + below_knee * l1 * l1,
            b: m2 * l2 * l2 / 3.0 + mf * l2 * l2 + 0.4 * mf * r * r,
            p: m1 * l1 / 2.0 + (mk + below_knee) * l1,
            s,
            l1s: l1 * s,
            armature: bench.servo.armature,
            gravity: bench.gravity,
        }
    }
}

/// A symmetric 3×3 matrix by its upper triangle: `[m00, m01, m02, m11, m12, m22]`.
pub type Sym3<L> = [L; 6];

/// The sines and cosines a configuration needs: `θ2`, `θ3` and the shank angle `φ = θ2 − θ3`
/// (by the angle-difference identities, as `kinematics` does).
#[derive(Debug, Clone, Copy)]
pub struct Trig<L: Lane> {
    /// `sin θ2`, `cos θ2`.
    pub hip: (L, L),
    /// `sin θ3`, `cos θ3`.
    pub knee: (L, L),
    /// `sin φ`, `cos φ`.
    pub shank: (L, L),
}

impl<L: Lane> Trig<L> {
    /// From the joint angles.
    #[inline(always)]
    pub fn new(hip: L, knee: L) -> Self {
        let (sa, ca) = lanes::sin_cos(hip);
        let (sb, cb) = lanes::sin_cos(knee);
        Self {
            hip: (sa, ca),
            knee: (sb, cb),
            shank: (sa * cb - ca * sb, ca * cb + sa * sb),
        }
    }
}

/// `(sin(a + d), cos(a + d))` from `(sin a, cos a)` for a small `d` (see [`Trig::rotated`]).
#[inline(always)]
fn turn<L: Lane>((s, c): (L, L), d: L) -> (L, L) {
    let d2 = d * d;
    // sin d = d + d³ (−1/6 + d² (1/120 + d² (−1/5040 + d²/362880)))
    let sp = d2
        .mul_add_c(1.0 / 362_880.0, -1.0 / 5_040.0)
        .mul_add(d2, d.splat(1.0 / 120.0))
        .mul_add(d2, d.splat(-1.0 / 6.0));
    let sd = (d * d2).mul_add(sp, d);
    // cos d − 1 = d² (−1/2 + d² (1/24 + d² (−1/720 + d²/40320)))
    let cp = d2
        .mul_add_c(1.0 / 40_320.0, -1.0 / 720.0)
        .mul_add(d2, d.splat(1.0 / 24.0))
        .mul_add(d2, d.splat(-0.5));
    let cm1 = d2 * cp;
    // sin(a + d) = s + (s (cos d − 1) + c sin d), cos(a + d) = c + (c (cos d − 1) − s sin d)
    (s + c.mul_add(sd, s * cm1), c + (-s).mul_add(sd, c * cm1))
}

impl<L: Lane> Trig<L> {
    /// The sines and cosines at the angles `to`, from these at the angles `from` by the
    /// angle-addition identities, for a small change `Δ = to − from` (an internal step's
    /// `h·θ̇`): `sin Δ` and `cos Δ` by their Taylor series to `Δ⁹` and `Δ⁸`, whose next
    /// terms are below `2^-53` relative for `|Δ| ≤ 0.1` rad (800 rad/s at the 1/8 ms step).
    /// Each call adds a rounding or two to the sines and cosines, so the caller starts again
    /// from [`Trig::new`] regularly (`DynamicsLanes`: at every servo frame).
    #[inline(always)]
    pub fn rotated(&self, from: [L; 2], to: [L; 2]) -> Self {
        let (sa, ca) = turn(self.hip, to[0] - from[0]);
        let (sb, cb) = turn(self.knee, to[1] - from[1]);
        Self {
            hip: (sa, ca),
            knee: (sb, cb),
            shank: (sa * cb - ca * sb, ca * cb + sa * sb),
        }
    }
}

impl Inertia {
    /// The mass matrix `M(q)` with the armature on the two servo joints' diagonal.
    ///
    /// ```text
    /// M = | m                  p cθ2 + s cφ           −s cφ            |
    ///     |                    a + b + 2 L1 s cθ3 + J  −(b + L1 s cθ3) |
    ///     | sym                                        b + J           |
    /// ```
    #[inline(always)]
    pub fn mass_matrix<L: Lane>(&self, t: &Trig<L>) -> Sym3<L> {
        let (_, ca) = t.hip;
        let (_, cb) = t.knee;
        let (_, cf) = t.shank;
        let z = ca.splat(0.0);
        let s_cf = cf * self.s;
        let coupling = cb * self.l1s + self.b;
        [
            z + self.mass,
            ca * self.p + s_cf,
            -s_cf,
            coupling * 2.0 + (self.a - self.b + self.armature),
            -coupling,
            z + (self.b + self.armature),
        ]
    }

    /// The bias forces `c(q, q̇) + g(q)` (Coriolis, centrifugal and gravity; MuJoCo's
    /// `qfrc_bias`), so that `M·q̈ + bias = τ`.
    ///
    /// ```text
    /// f_x = −(p sθ2 θ̇2² + s sφ φ̇²)
    /// f_a = L1 s sθ3 φ̇² + g p sθ2          (the thigh's equation in (x, θ2, φ))
    /// f_φ = −L1 s sθ3 θ̇2² + g s sφ         (the shank's)
    /// bias = (f_x, f_a + f_φ, −f_φ)         (φ̇ = θ̇2 − θ̇3)
    /// ```
    #[inline(always)]
    pub fn bias<L: Lane>(&self, t: &Trig<L>, v: &[L; 3]) -> [L; 3] {
        let (sa, _) = t.hip;
        let (sb, _) = t.knee;
        let (sf, _) = t.shank;
        let wa = v[1];
        let wf = v[1] - v[2];
        let wa2 = wa * wa;
        let wf2 = wf * wf;
        let f_x = -(sa * wa2 * self.p + sf * wf2 * self.s);
        let f_a = sb * wf2 * self.l1s + sa * (self.gravity * self.p);
        let f_f = sf * (self.gravity * self.s) - sb * wa2 * self.l1s;
        [f_x, f_a + f_f, -f_f]
    }

    /// The kinetic energy `½ q̇ᵀ M q̇` (armature included) plus the potential
    /// `−g (p cos θ2 + s cos φ)` (zero-point: the hip), in J.
    #[inline(always)]
    pub fn energy<L: Lane>(&self, t: &Trig<L>, v: &[L; 3]) -> L {
        let m = self.mass_matrix(t);
        let kinetic = (m[0] * v[0] * v[0]
            + m[3] * v[1] * v[1]
            + m[5] * v[2] * v[2]
            + (m[1] * v[0] * v[1] + m[2] * v[0] * v[2] + m[4] * v[1] * v[2]) * 2.0)
            * 0.5;
        let potential = -(t.hip.1 * self.p + t.shank.1 * self.s) * self.gravity;
        kinetic + potential
    }
}

/// A symmetric 4×4 matrix by its upper triangle:
/// `[m00, m01, m02, m03, m11, m12, m13, m22, m23, m33]`.
pub type Sym4<L> = [L; 10];

impl Inertia {
    /// The one-sided rail's extra column of the mass matrix, for the carriage height `y_b`
    /// as a fourth coordinate: `(M[x_b][y_b], M[θ2][y_b], M[θ3][y_b]) = (0, p sθ2 + s sφ,
    /// −s sφ)`; `M[y_b][y_b]` is the total mass.
    #[inline(always)]
    pub fn lift_column<L: Lane>(&self, t: &Trig<L>) -> [L; 3] {
        let (sa, _) = t.hip;
        let (sf, _) = t.shank;
        let s_sf = sf * self.s;
        [sa.splat(0.0), sa * self.p + s_sf, -s_sf]
    }

    /// The one-sided rail's bias force on `y_b`: `p cθ2 θ̇2² + s cφ φ̇² + m g` (the bias
    /// on the other coordinates does not change).
    #[inline(always)]
    pub fn lift_bias<L: Lane>(&self, t: &Trig<L>, v: &[L; 3]) -> L {
        let (_, ca) = t.hip;
        let (_, cf) = t.shank;
        let wf = v[1] - v[2];
        ca * v[1] * v[1] * self.p + cf * wf * wf * self.s + self.mass * self.gravity
    }

    /// [`energy`](Self::energy) with the carriage at height `y` moving at `vy` (one-sided
    /// rail): adds `½ m vy² + vy·(column · q̇) + m g y`.
    #[inline(always)]
    pub fn energy_lifted<L: Lane>(&self, t: &Trig<L>, v: &[L; 3], y: L, vy: L) -> L {
        let col = self.lift_column(t);
        let cross = col[1] * v[1] + col[2] * v[2];
        self.energy(t, v)
            + vy * vy * (0.5 * self.mass)
            + vy * cross
            + y * (self.mass * self.gravity)
    }
}

/// Solves `m·x = rhs` for a symmetric positive definite 4×4 `m` by its `L·D·Lᵀ`
/// factorisation in closed form (no square root, no branch).
#[inline(always)]
pub fn sym_solve4<L: Lane>(m: &Sym4<L>, rhs: &[L; 4]) -> [L; 4] {
    // Each pivot's reciprocal once, reused (four divisions rather than ten).
    let one = m[0].splat(1.0);
    let d0 = m[0];
    let r0 = one / d0;
    let l10 = m[1] * r0;
    let l20 = m[2] * r0;
    let l30 = m[3] * r0;
    let d1 = m[4] - l10 * m[1];
    let r1 = one / d1;
    let l21 = (m[5] - l20 * m[1]) * r1;
    let l31 = (m[6] - l30 * m[1]) * r1;
    let d2 = m[7] - l20 * m[2] - l21 * l21 * d1;
    let r2 = one / d2;
    let l32 = (m[8] - l30 * m[2] - l31 * l21 * d1) * r2;
    let d3 = m[9] - l30 * m[3] - l31 * l31 * d1 - l32 * l32 * d2;
    let y0 = rhs[0];
    let y1 = rhs[1] - l10 * y0;
    let y2 = rhs[2] - l20 * y0 - l21 * y1;
    let y3 = rhs[3] - l30 * y0 - l31 * y1 - l32 * y2;
    let x3 = y3 / d3;
    let x2 = y2 * r2 - l32 * x3;
    let x1 = y1 * r1 - l21 * x2 - l31 * x3;
    let x0 = y0 * r0 - l10 * x1 - l20 * x2 - l30 * x3;
    [x0, x1, x2, x3]
}

/// `m·x` for a symmetric `m`.
#[inline(always)]
pub fn sym_mul<L: Lane>(m: &Sym3<L>, x: &[L; 3]) -> [L; 3] {
    [
        m[0] * x[0] + m[1] * x[1] + m[2] * x[2],
        m[1] * x[0] + m[3] * x[1] + m[4] * x[2],
        m[2] * x[0] + m[4] * x[1] + m[5] * x[2],
    ]
}

/// Solves `m·x = rhs` for a symmetric positive definite `m` in closed form by its adjugate
/// (Cramer's rule): `x = adj(m)·rhs / det m`, one division and no square root, no branch. A
/// matrix that is not positive definite gives non-finite or meaningless lanes, never a panic.
#[inline(always)]
pub fn sym_solve<L: Lane>(m: &Sym3<L>, rhs: &[L; 3]) -> [L; 3] {
    sym_solve_scaled(m, rhs, 1.0)
}

/// `c·m⁻¹·rhs`, as [`sym_solve`], the constant `c` folded into its one division (`c/det m`).
#[inline(always)]
pub(crate) fn sym_solve_scaled<L: Lane>(m: &Sym3<L>, rhs: &[L; 3], c: f64) -> [L; 3] {
    // The cofactors, each `a·b − c·d` with one fused rounding.
    let c00 = m[3].mul_add(m[5], -(m[4] * m[4]));
    let c01 = m[2].mul_add(m[4], -(m[1] * m[5]));
    let c02 = m[1].mul_add(m[4], -(m[2] * m[3]));
    let c11 = m[0].mul_add(m[5], -(m[2] * m[2]));
    let c12 = m[1].mul_add(m[2], -(m[0] * m[4]));
    let c22 = m[0].mul_add(m[3], -(m[1] * m[1]));
    let det = m[2].mul_add(c02, m[0].mul_add(c00, m[1] * c01));
    let scale = (det.splat(c)) / det;
    let [r0, r1, r2] = *rhs;
    [
        r2.mul_add(c02, r0.mul_add(c00, r1 * c01)) * scale,
        r2.mul_add(c12, r0.mul_add(c01, r1 * c11)) * scale,
        r2.mul_add(c22, r0.mul_add(c02, r1 * c12)) * scale,
    ]
}

/// A symmetric 2×2 matrix by its upper triangle: `[m00, m01, m11]`.
pub type Sym2<L> = [L; 3];

/// The mass matrix of two legs on one carriage, `q = (x_b, θ2a, θ3a, θ2b, θ3b)`, by its
/// blocks: block-arrowhead, each leg's 2×2 block coupled only to the carriage's coordinate
/// (the legs do not couple to each other directly).
///
/// ```text
/// M = | corner   columns[0]ᵀ   columns[1]ᵀ |
///     | .        blocks[0]     0           |
///     | .        0             blocks[1]   |
/// ```
#[derive(Debug, Clone, Copy)]
pub struct ArrowMatrix<L: Lane> {
    /// `M[x_b][x_b]`: the carriage and both legs' mass (kg).
    pub corner: L,
    /// Each leg's coupling to `x_b`, `(M[x_b][θ2], M[x_b][θ3])`.
    pub columns: [[L; 2]; 2],
    /// Each leg's own 2×2 block in `(θ2, θ3)`.
    pub blocks: [Sym2<L>; 2],
}

impl<L: Lane> ArrowMatrix<L> {
    /// The dense 5×5 matrix (rows and columns in `q`'s order).
    pub fn dense(&self) -> [[L; 5]; 5] {
        let z = self.corner.splat(0.0);
        let mut m = [[z; 5]; 5];
        m[0][0] = self.corner;
        for (i, (c, b)) in self.columns.iter().zip(&self.blocks).enumerate() {
            let (r0, r1) = (1 + 2 * i, 2 + 2 * i);
            m[0][r0] = c[0];
            m[0][r1] = c[1];
            m[r0][0] = c[0];
            m[r1][0] = c[1];
            m[r0][r0] = b[0];
            m[r0][r1] = b[1];
            m[r1][r0] = b[1];
            m[r1][r1] = b[2];
        }
        m
    }

    /// `m·x`.
    pub fn mul(&self, x: &[L; 5]) -> [L; 5] {
        let mut y = [x[0] * self.corner; 5];
        for i in 0..2 {
            let (c, b) = (self.columns[i], self.blocks[i]);
            let (a, d) = (x[1 + 2 * i], x[2 + 2 * i]);
            y[0] = y[0] + c[0] * a + c[1] * d;
            y[1 + 2 * i] = c[0] * x[0] + b[0] * a + b[1] * d;
            y[2 + 2 * i] = c[1] * x[0] + b[1] * a + b[2] * d;
        }
        y
    }

    /// Solves `m·x = rhs` by the Schur complement on the carriage's coordinate: with each
    /// leg's block `B` solved in closed form (`u = B⁻¹ c`, `w = B⁻¹ r`, its adjugate and one
    /// division), `x_b = (r_0 − Σ c·w) / (corner − Σ c·u)` and each leg's `w − u x_b`. Three
    /// divisions, no square root, no branch; the legs enter symmetrically, so swapping them
    /// swaps the solution's blocks to the bit. For a positive definite `m` (every block and
    /// the complement positive); otherwise non-finite or meaningless lanes, never a panic.
    #[inline(always)]
    pub fn solve(&self, rhs: &[L; 5]) -> [L; 5] {
        let one = self.corner.splat(1.0);
        let mut u = [[one; 2]; 2];
        let mut w = [[one; 2]; 2];
        for i in 0..2 {
            let [b00, b01, b11] = self.blocks[i];
            let c = self.columns[i];
            let r = [rhs[1 + 2 * i], rhs[2 + 2 * i]];
            let inv = one / b00.mul_add(b11, -(b01 * b01));
            u[i] = [
                b11.mul_add(c[0], -(b01 * c[1])) * inv,
                b00.mul_add(c[1], -(b01 * c[0])) * inv,
            ];
            w[i] = [
                b11.mul_add(r[0], -(b01 * r[1])) * inv,
                b00.mul_add(r[1], -(b01 * r[0])) * inv,
            ];
        }
        let dot = |c: [L; 2], x: [L; 2]| c[0].mul_add(x[0], c[1] * x[1]);
        let cols = self.columns;
        let schur = self.corner - (dot(cols[0], u[0]) + dot(cols[1], u[1]));
        let x0 = (rhs[0] - (dot(cols[0], w[0]) + dot(cols[1], w[1]))) / schur;
        [
            x0,
            (-u[0][0]).mul_add(x0, w[0][0]),
            (-u[0][1]).mul_add(x0, w[0][1]),
            (-u[1][0]).mul_add(x0, w[1][0]),
            (-u[1][1]).mul_add(x0, w[1][1]),
        ]
    }
}

impl Inertia {
    /// The mass matrix of two legs of this bench on one carriage at the legs' sines and
    /// cosines `t`: each leg's column and block are [`mass_matrix`](Self::mass_matrix)'s,
    /// the corner `mass` is the carriage's and both legs' mass (the carriage counted once).
    #[inline(always)]
    pub fn two_leg_mass_matrix<L: Lane>(&self, mass: f64, t: &[Trig<L>; 2]) -> ArrowMatrix<L> {
        let [a, b] = [self.mass_matrix(&t[0]), self.mass_matrix(&t[1])];
        ArrowMatrix {
            corner: a[0].splat(mass),
            columns: [[a[1], a[2]], [b[1], b[2]]],
            blocks: [[a[3], a[4], a[5]], [b[3], b[4], b[5]]],
        }
    }

    /// The bias forces of two legs on one carriage (`q̇ = (ẋ_b, θ̇2a, θ̇3a, θ̇2b, θ̇3b)`): each
    /// leg's rows are [`bias`](Self::bias)'s, the carriage's the sum of both legs' `f_x`.
    #[inline(always)]
    pub fn two_leg_bias<L: Lane>(&self, t: &[Trig<L>; 2], v: &[L; 5]) -> [L; 5] {
        let a = self.bias(&t[0], &[v[0], v[1], v[2]]);
        let b = self.bias(&t[1], &[v[0], v[3], v[4]]);
        [a[0] + b[0], a[1], a[2], b[1], b[2]]
    }

    /// The mechanical energy `½ q̇ᵀ M q̇ + V` of two legs on one carriage (J), `V` the sum of
    /// both legs' potentials (zero-point: the hips' height).
    #[inline(always)]
    pub fn two_leg_energy<L: Lane>(&self, mass: f64, t: &[Trig<L>; 2], v: &[L; 5]) -> L {
        let m = self.two_leg_mass_matrix(mass, t);
        let mv = m.mul(v);
        let mut kinetic = v[0] * mv[0];
        for i in 1..5 {
            kinetic = kinetic + v[i] * mv[i];
        }
        let potential = |t: &Trig<L>| -(t.hip.1 * self.p + t.shank.1 * self.s) * self.gravity;
        kinetic * 0.5 + (potential(&t[0]) + potential(&t[1]))
    }
}
