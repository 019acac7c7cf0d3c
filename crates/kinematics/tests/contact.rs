//! Touchdown, stance and lift-off on poses computed by hand (numbers from the spec's formulas
//! evaluated separately in double precision), and the forward kinematics they imply.

use kinematics::{Contact, JointAngles, Leg, LegGeometry};

const TOL: f64 = 1e-12;

fn cmd(hip: f64, knee: f64) -> JointAngles {
    JointAngles { hip, knee }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < TOL
}

/// sqrt((L1 + L2)^2 - h^2) at the defaults: the straight leg's ground span.
const STRAIGHT_SPAN: f64 = 0.08717797887081348;

#[test]
fn a_straight_leg_touches_down_ahead_and_solves_the_hip_angle() {
    let mut leg = Leg::new(LegGeometry::default());
    let pose = leg.step(cmd(0.0, 0.0));
    assert!(pose.stance);
    assert_eq!(pose.x_b, 0.0, "the body does not move at touchdown");
    assert_eq!(pose.angles.knee, 0.0);
    // theta2 = atan2(x_c, h) = 0.4510268117962625 (the spec's "theta2(0) is the solved angle").
    assert!(
        close(pose.angles.hip, 0.4510268117962625),
        "{}",
        pose.angles.hip
    );
    let Contact::Stance(s) = leg.contact() else {
        panic!("not in stance")
    };
    assert!(close(s.foot_x, STRAIGHT_SPAN) && s.side == 1.0, "{s:?}");
    let foot = leg.geometry().foot(pose.x_b, pose.angles);
    assert!(
        close(foot.x, STRAIGHT_SPAN) && foot.y.abs() < TOL,
        "{foot:?}"
    );
}

#[test]
fn a_short_leg_is_in_flight_with_the_commanded_angles() {
    let mut leg = Leg::at(LegGeometry::default(), 0.5);
    // reach = 0.1 + 0.1 cos(-1) = 0.154 < 0.18.
    let pose = leg.step(cmd(0.0, 1.0));
    assert!(!pose.stance);
    assert_eq!(pose.angles, cmd(0.0, 1.0));
    assert_eq!(pose.x_b, 0.5);
    assert_eq!(leg.contact(), Contact::Flight);
}

#[test]
fn touchdown_behind_the_hip_pins_the_foot_behind() {
    let mut leg = Leg::at(LegGeometry::default(), 1.0);
    // reach = 0.2 cos(0.3) = 0.191 >= 0.18, foot x-offset 0.2 sin(-0.3) < 0: s = -1.
    let pose = leg.step(cmd(-0.3, 0.0));
    assert!(pose.stance);
    assert_eq!(pose.x_b, 1.0);
    let Contact::Stance(s) = leg.contact() else {
        panic!("not in stance")
    };
    assert_eq!(s.side, -1.0);
    assert!(close(s.foot_x, 1.0 - STRAIGHT_SPAN));
    assert!(
        close(pose.angles.hip, -0.4510268117962625),
        "{}",
        pose.angles.hip
    );
}

#[test]
fn stance_slides_the_body_with_zero_slip_and_ignores_the_hip_command() {
    let mut leg = Leg::new(LegGeometry::default());
    leg.step(cmd(0.0, 0.0));
    // Knee 0.6: d^2 = 0.02 (1 + cos 0.6), span = sqrt(d^2 - h^2), x_b = x_c - span.
    let pose = leg.step(cmd(0.0, 0.6));
    assert!(pose.stance);
    assert!(close(pose.x_b, 0.023094343688392846), "{}", pose.x_b);
    assert!(
        close(pose.angles.hip, 0.6420279228150694),
        "{}",
        pose.angles.hip
    );
    assert_eq!(pose.angles.knee, 0.6);
    let foot = leg.geometry().foot(pose.x_b, pose.angles);
    assert!(
        close(foot.x, STRAIGHT_SPAN) && foot.y.abs() < TOL,
        "foot slipped: {foot:?}"
    );
    // Another hip command with the same knee and the leg still reaching: the same pose.
    let again = leg.step(cmd(0.05, 0.6)); // reach 0.185
    assert_eq!(again, pose);
}

#[test]
fn lift_off_leaves_the_body_where_it_is_and_the_next_touchdown_pins_anew() {
    let g = LegGeometry::default();
    let mut leg = Leg::new(g);
    leg.step(cmd(0.0, 0.0));
    let stance = leg.step(cmd(0.0, 0.6));
    // reach = 0.1 cos(0.8) + 0.1 cos(0.2) = 0.1677 < 0.18: lift-off.
    let flight = leg.step(cmd(0.8, 0.6));
    assert!(!flight.stance);
    assert_eq!(flight.x_b, stance.x_b);
    assert_eq!(flight.angles, cmd(0.8, 0.6));
    // Straighten ahead again: a new foot pin, relative to the moved body.
    let down = leg.step(cmd(0.1, 0.0));
    assert!(down.stance && down.x_b == stance.x_b);
    let Contact::Stance(s) = leg.contact() else {
        panic!("not in stance")
    };
    assert!(close(s.foot_x, stance.x_b + STRAIGHT_SPAN));
}

#[test]
fn non_finite_commands_do_not_panic_and_do_not_move_the_body() {
    let mut leg = Leg::at(LegGeometry::default(), 0.25);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let pose = leg.step(cmd(bad, bad));
        assert!(!pose.stance);
        assert_eq!(pose.x_b, 0.25);
    }
}

#[test]
fn geometry_validation_names_the_field() {
    let bad = LegGeometry {
        l2: -0.1,
        ..LegGeometry::default()
    };
    let e = bad.validate().unwrap_err();
    assert_eq!(e.field, "l2");
    assert!(e.to_string().contains("leg.l2 = -0.1"), "{e}");
    assert!(
        LegGeometry {
            hip_height: f64::NAN,
            ..LegGeometry::default()
        }
        .validate()
        .is_err()
    );
    assert!(LegGeometry::default().validate().is_ok());
}
