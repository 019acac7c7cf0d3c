//! The two-leg carrier rule (`docs/model.md`, "Two legs"): its invariants on random command
//! sequences, and its reduction to the one-leg model.

use kinematics::{JointAngles, Leg, LegGeometry, TwoLegs};
use proptest::prelude::*;

/// A command sequence: `(hip, knee)` per leg per step, over the range the CPGs produce
/// (both in and out of reach of the ground).
fn commands(steps: usize) -> impl Strategy<Value = Vec<[(f64, f64); 2]>> {
    let one = (-0.6..1.2_f64, 0.0..1.6_f64);
    prop::collection::vec([one.clone(), one], 1..steps)
}

/// Commands drifting smoothly, as a CPG's do (the carrier changes only at touchdowns).
fn smooth(start: [(f64, f64); 2], deltas: &[[(f64, f64); 2]]) -> Vec<[(f64, f64); 2]> {
    let mut c = start;
    deltas
        .iter()
        .map(|d| {
            for (leg, (dh, dk)) in c.iter_mut().zip(d) {
                leg.0 = (leg.0 + dh * 0.05).clamp(-0.6, 1.2);
                leg.1 = (leg.1 + dk * 0.05).clamp(0.0, 1.6);
            }
            c
        })
        .collect()
}

const AIR: (f64, f64) = (1.2, 1.6); // reach 0.1 cos 1.2 + 0.1 cos(-0.4) < 0.18: always flight

proptest! {
    /// With the second leg always in the air, the first is the one-leg model to the bit.
    #[test]
    fn with_one_leg_in_the_air_the_other_is_the_one_leg_model(cmds in commands(200)) {
        let geometry = LegGeometry::default();
        let mut pair = TwoLegs::new((), geometry, [0.0, 0.0]);
        let mut one = Leg::new(geometry);
        for [(hip, knee), _] in cmds {
            let [a, b] = pair.step([(hip, knee), AIR]);
            let p = one.step(JointAngles { hip, knee });
            prop_assert!(!b.stance);
            prop_assert_eq!(a.x_b.to_bits(), p.x_b.to_bits());
            prop_assert_eq!(a.hip.to_bits(), p.angles.hip.to_bits());
            prop_assert_eq!(a.stance, p.stance);
        }
        prop_assert_eq!(pair.slip(), 0.0);
    }

    /// Every foot on the ground is on the ground line; the carrier's foot does not move
    /// while it carries; the body moves only when a foot is down; the legs share one `x_b`;
    /// slip only grows.
    #[test]
    fn the_carrier_rule_keeps_its_invariants(
        start in [(-0.6..1.2_f64, 0.0..1.6_f64), (-0.6..1.2_f64, 0.0..1.6_f64)],
        deltas in prop::collection::vec([(-1.0..1.0_f64, -1.0..1.0_f64), (-1.0..1.0_f64, -1.0..1.0_f64)], 1..300),
        hips in (0.0..0.15_f64, -0.15..0.0_f64),
    ) {
        let geometry = LegGeometry::default();
        let mut pair = TwoLegs::new((), geometry, [hips.0, hips.1]);
        let mut last_x_b = 0.0;
        let mut last_carrier = None;
        let mut last_foot = [None, None];
        let mut last_slip = 0.0;
        for cmd in smooth(start, &deltas) {
            let poses = pair.step(cmd);
            prop_assert_eq!(poses[0].x_b.to_bits(), poses[1].x_b.to_bits());
            let carrier = pair.carrier();
            for (i, pose) in poses.iter().enumerate() {
                let angles = JointAngles { hip: pose.hip, knee: pose.knee };
                let foot = geometry.foot(pose.x_b + [hips.0, hips.1][i], angles);
                if pose.stance {
                    prop_assert!(foot.y.abs() < 1e-12, "leg {i}'s foot at y = {}", foot.y);
                    let held = pair.foot_x(i).unwrap();
                    prop_assert!((foot.x - held).abs() < 1e-12, "leg {i}: {} vs {held}", foot.x);
                }
                prop_assert_eq!(pose.knee, cmd[i].1, "the knee follows its command");
            }
            if carrier.is_some() && carrier == last_carrier {
                let i = carrier.unwrap();
                prop_assert_eq!(pair.foot_x(i), last_foot[i], "the carrier's foot stays put");
            }
            if carrier.is_none() {
                prop_assert_eq!(poses[0].x_b, last_x_b, "no foot down: the body stays");
            }
            prop_assert!(pair.slip() >= last_slip);
            last_slip = pair.slip();
            last_x_b = poses[0].x_b;
            last_carrier = carrier;
            last_foot = [pair.foot_x(0), pair.foot_x(1)];
        }
    }
}

#[test]
fn a_leg_landing_while_the_other_stands_is_dragged() {
    let geometry = LegGeometry::default();
    let mut pair = TwoLegs::new((), geometry, [0.05, -0.05]);
    // The front leg lands first; the rear one lands a step later.
    pair.step([(0.0, 0.0), AIR]);
    assert_eq!(pair.carrier(), Some(0));
    pair.step([(0.0, 0.0), (0.0, 0.0)]);
    assert_eq!(pair.carrier(), Some(0), "the leg down first keeps carrying");
    let rear_before = pair.foot_x(1).unwrap();
    let [front, rear] = pair.step([(0.0, 0.4), (0.0, 0.0)]);
    assert!(front.x_b > 0.0, "the front knee's bend moves the body");
    let rear_after = pair.foot_x(1).unwrap();
    assert!(
        (rear_after - rear_before - front.x_b).abs() < 1e-15,
        "the rear foot slides with the body"
    );
    assert!((pair.slip() - front.x_b).abs() < 1e-15);
    assert!(rear.stance);
    // The front leg lifts off: the rear one carries from where it was dragged to.
    let [_, rear] = pair.step([AIR, (0.0, 0.2)]);
    assert_eq!(pair.carrier(), Some(1));
    assert!(rear.x_b > front.x_b);
}
