//! Two legs on one rigid carriage: the one-leg hybrid rule per leg, and the carrier rule for
//! when both feet are on the ground (`docs/model.md`, "Two legs").
//!
//! Each leg has its hip at `x_b + hip_x` on the carriage and applies the one-leg rule of
//! [`crate::Leg::step`] to its own commands: stance iff its commanded leg reaches the ground,
//! the foot pinned at touchdown, the knee following its command. A rigid carriage cannot keep
//! two pinned feet when the legs disagree about `x_b`, so one leg carries the body:
//!
//! - with one foot on the ground, that leg carries it (zero slip, as with one leg);
//! - with both, the leg that has been on the ground longer carries it (on a tie, the first
//!   leg), and the other foot is dragged along the ground with the carriage: it stays on the
//!   ground line, at the offset its knee command gives, and its slip is the distance it slides.
//!
//! With the second leg always in the air this is the one-leg model to the bit.

use lanes::Lane;

use crate::contact::PoseLanes;
use crate::geometry::LegGeometry;

/// One leg of a pair: where its foot is pinned and on which side of its hip.
#[derive(Debug, Clone, Copy)]
struct Foot<L: Lane> {
    foot_x: L,
    side: L,
    stance: L::Mask,
}

/// What a step of one leg of the pair computes before the carrier rule decides `x_b`.
struct Proposal<L: Lane> {
    ground: L::Mask,
    touchdown: L::Mask,
    span: L,
    sin_knee: L,
    cos_knee: L,
    /// The body position that keeps this leg's foot pinned.
    x_b: L,
}

/// Two legs of one geometry on one carriage, a pair per lane of `L`, stepped by the carrier
/// rule (see the module docs). [`TwoLegs`] is its `f64` instance.
///
/// ```
/// use kinematics::{LegGeometry, TwoLegLanes};
/// let mut legs = TwoLegLanes::<f64>::new((), LegGeometry::default(), [0.05, -0.05]);
/// // Both straight legs reach the ground at once: the first leg carries the body.
/// let [front, rear] = legs.step([(0.0, 0.0), (0.0, 0.0)]);
/// assert!(front.stance && rear.stance);
/// // Bending the first knee moves the body; the rear foot slides with it.
/// let [front, rear] = legs.step([(0.0, 0.3), (0.0, 0.0)]);
/// assert!(front.x_b > 0.0 && rear.x_b == front.x_b);
/// assert!(legs.slip() > 0.0);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct TwoLegLanes<L: Lane> {
    geometry: LegGeometry,
    hip_x: [f64; 2],
    x_b: L,
    feet: [Foot<L>; 2],
    /// Whether the second leg carries the body (else the first does, or nobody in flight).
    second_carries: L::Mask,
    /// The distance the dragged feet have slid so far (m).
    slip: L,
}

impl<L: Lane> TwoLegLanes<L> {
    /// Both legs in flight with the carriage at `x_b = 0` and the hips at `hip_x` on it.
    pub fn new(token: L::Token, geometry: LegGeometry, hip_x: [f64; 2]) -> Self {
        let zero = L::from_fn(token, |_| 0.0);
        let foot = Foot {
            foot_x: zero,
            side: zero.splat(1.0),
            stance: zero.lt(zero),
        };
        Self {
            geometry,
            hip_x,
            x_b: zero,
            feet: [foot; 2],
            second_carries: zero.lt(zero),
            slip: zero,
        }
    }

    /// The legs' geometry.
    pub fn geometry(&self) -> LegGeometry {
        self.geometry
    }

    /// The hips' positions on the carriage (m).
    pub fn hip_x(&self) -> [f64; 2] {
        self.hip_x
    }

    /// The carriage position `x_b` (m).
    pub fn x_b(&self) -> L {
        self.x_b
    }

    /// The distance the dragged feet have slid so far (m, summed over both legs).
    pub fn slip(&self) -> L {
        self.slip
    }

    /// The first step of the one-leg rule for leg `i`: mode, touchdown pin, and the body
    /// position its pinned foot asks for.
    #[inline(always)]
    fn propose(&mut self, i: usize, hip: L, knee: L) -> Proposal<L> {
        let g = &self.geometry;
        let h = hip.splat(g.hip_height);
        let zero = hip.splat(0.0);
        let hip_x = hip.splat(self.hip_x[i]);
        let (sin_hip, cos_hip) = lanes::sin_cos(hip);
        let (sin_knee, cos_knee) = lanes::sin_cos(knee);
        let (ahead, below) = g.foot_offset_lanes((sin_hip, cos_hip), (sin_knee, cos_knee));
        let ground = (-below).ge(h);
        let span = g.ground_span_lanes(cos_knee);
        let foot = &mut self.feet[i];
        let touchdown = ground & !foot.stance;
        let side = L::select(ahead.lt(zero), hip.splat(-1.0), hip.splat(1.0));
        foot.foot_x = L::select(touchdown, self.x_b + hip_x + side * span, foot.foot_x);
        foot.side = L::select(touchdown, side, foot.side);
        Proposal {
            ground,
            touchdown,
            span,
            sin_knee,
            cos_knee,
            x_b: foot.foot_x - foot.side * span - hip_x,
        }
    }

    /// Applies the one-leg rule to each leg's commanded `(hip, knee)` and the carrier rule to
    /// the carriage; returns each leg's actual pose (both with the one `x_b`).
    #[inline(always)]
    pub fn step(&mut self, cmd: [(L, L); 2]) -> [PoseLanes<L>; 2] {
        let [(hip0, knee0), (hip1, knee1)] = cmd;
        let a = self.propose(0, hip0, knee0);
        let b = self.propose(1, hip1, knee1);
        // Who carries: the only leg down; with both down, the one that was down already
        // (a leg touching down while the other stands is dragged); a tie stays as it was,
        // and two touchdowns at once go to the first leg.
        let both = a.ground & b.ground;
        let only_b = b.ground & !a.ground;
        let b_was_down = both & a.touchdown & !b.touchdown;
        let keep = both & !a.touchdown & !b.touchdown;
        self.second_carries = only_b | b_was_down | (keep & self.second_carries);
        let carried = L::select(self.second_carries, b.x_b, a.x_b);
        self.x_b = L::select(a.ground | b.ground, carried, self.x_b);
        // The dragged foot moves with the carriage, at its knee's ground offset.
        let drag = [both & self.second_carries, both & !self.second_carries];
        let poses = [(&a, hip0, knee0), (&b, hip1, knee1)];
        let g = self.geometry;
        let h = hip0.splat(g.hip_height);
        let zero = hip0.splat(0.0);
        let mut out = [PoseLanes {
            hip: zero,
            knee: zero,
            x_b: zero,
            stance: zero.lt(zero),
        }; 2];
        for (i, (p, hip, knee)) in poses.into_iter().enumerate() {
            let hip_x = hip.splat(self.hip_x[i]);
            let foot = &mut self.feet[i];
            let dragged = self.x_b + hip_x + foot.side * p.span;
            let moved = dragged - foot.foot_x;
            let slid = L::select(moved.lt(zero), -moved, moved);
            self.slip = self.slip + L::select(drag[i], slid, zero);
            foot.foot_x = L::select(drag[i], dragged, foot.foot_x);
            foot.stance = p.ground;
            let phi = lanes::atan2(foot.foot_x - (self.x_b + hip_x), h);
            let alpha = lanes::atan2(p.sin_knee * g.l2, p.cos_knee * g.l2 + g.l1);
            out[i] = PoseLanes {
                hip: L::select(p.ground, phi + alpha, hip),
                knee,
                x_b: self.x_b,
                stance: p.ground,
            };
        }
        out
    }
}

/// [`TwoLegLanes`] at one lane: a pair of legs on one carriage, what the two-leg walker steps.
pub type TwoLegs = TwoLegLanes<f64>;

impl TwoLegs {
    /// The leg that carries the body (`0` or `1`), or `None` with both feet in the air.
    pub fn carrier(&self) -> Option<usize> {
        match (self.feet[0].stance, self.feet[1].stance) {
            (false, false) => None,
            (true, false) => Some(0),
            (false, true) => Some(1),
            (true, true) => Some(usize::from(self.second_carries)),
        }
    }

    /// Where leg `i`'s foot is held on the ground (m), or `None` in flight.
    pub fn foot_x(&self, i: usize) -> Option<f64> {
        let foot = self.feet.get(i)?;
        foot.stance.then_some(foot.foot_x)
    }
}
