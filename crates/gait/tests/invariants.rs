use gait::{Genome, SearchBox, Settings, Simulator, Trace};
use proptest::prelude::*;

fn genome() -> impl Strategy<Value = Genome> {
    proptest::array::uniform12(0.0..=1.0f64).prop_map(|u| SearchBox::default().genome_at(&u))
}

fn trace(genome: &Genome) -> Trace {
    let sim = Simulator::new(Settings::default()).unwrap();
    let mut trace = Trace::with_capacity(10_001, false);
    sim.rollout(genome, &mut trace).unwrap();
    trace
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn the_foot_is_never_below_the_ground(g in genome()) {
        let t = trace(&g);
        for (k, &y) in t.y_foot().iter().enumerate() {
            prop_assert!(y >= -1e-9, "y_f({k}) = {y}");
        }
    }

    #[test]
    fn the_foot_stays_put_in_stance_and_the_body_in_flight(g in genome()) {
        let t = trace(&g);
        for k in 1..t.len() {
            if t.stance()[k] && t.stance()[k - 1] {
                prop_assert!((t.x_foot()[k] - t.x_foot()[k - 1]).abs() < 1e-9,
                    "foot slipped at {k}: {} -> {}", t.x_foot()[k - 1], t.x_foot()[k]);
                prop_assert!(t.y_foot()[k].abs() < 1e-9, "foot off the ground in stance at {k}");
            }
            if !t.stance()[k] {
                prop_assert_eq!(t.x_b()[k], t.x_b()[k - 1], "body moved in flight at {}", k);
            }
        }
    }

    #[test]
    fn the_body_does_not_jump_at_touchdown_or_lift_off(g in genome()) {
        let t = trace(&g);
        for k in 1..t.len() {
            if t.stance()[k] != t.stance()[k - 1] {
                prop_assert!((t.x_b()[k] - t.x_b()[k - 1]).abs() < 1e-12,
                    "x_b jumps at mode change {k}: {} -> {}", t.x_b()[k - 1], t.x_b()[k]);
            }
        }
    }

    #[test]
    fn joints_follow_their_commands_where_the_mode_says(g in genome()) {
        let t = trace(&g);
        for k in 0..t.len() {
            prop_assert_eq!(t.theta3()[k], t.theta3_cmd()[k], "knee at {}", k);
            if !t.stance()[k] {
                prop_assert_eq!(t.theta2()[k], t.theta2_cmd()[k], "hip in flight at {}", k);
            }
            prop_assert_eq!(t.theta2_cmd()[k], t.v2()[k]);
            prop_assert_eq!(t.theta3_cmd()[k], t.v3()[k]);
        }
    }

    #[test]
    fn the_hip_to_foot_distance_is_set_by_the_knee_alone(g in genome()) {
        // The body height never changes: the foot, at the leg's length from a hip at height h.
        let t = trace(&g);
        let leg = Settings::default().leg;
        for k in 0..t.len() {
            let (dx, dy) = (t.x_foot()[k] - t.x_b()[k], t.y_foot()[k] - leg.hip_height);
            let d2 = leg.hip_to_foot_squared(t.theta3()[k]);
            prop_assert!((dx * dx + dy * dy - d2).abs() < 1e-12, "leg length at {}", k);
        }
    }

    #[test]
    fn scoring_equals_tracing_and_the_costs_follow_the_spec(g in genome()) {
        let sim = Simulator::new(Settings::default()).unwrap();
        let t = trace(&g);
        let costs = sim.score(&g).unwrap();
        let sum_x: f64 = t.x_b()[1..].iter().sum();
        let energy: f64 = (1..t.len()).map(|k| t.theta2()[k] * t.theta2()[k] + t.theta3()[k] * t.theta3()[k]).sum();
        let violation: f64 =
            (1..t.len()).map(|k| (-t.theta2()[k]).max(0.0) + (-t.theta3()[k]).max(0.0)).sum();
        prop_assert_eq!(costs.j1, -sum_x);
        prop_assert_eq!(costs.energy, energy);
        prop_assert_eq!(costs.j2, -sum_x + energy);
        prop_assert_eq!(costs.violation, violation);
        prop_assert_eq!(costs.distance, t.x_b()[t.len() - 1] - t.x_b()[0]);
    }
}

#[test]
fn every_run_starts_with_a_touchdown_at_the_solved_hip_angle() {
    let t = trace(&Genome::EXAMPLE);
    let leg = Settings::default().leg;
    let x_c = ((leg.l1 + leg.l2).powi(2) - leg.hip_height.powi(2)).sqrt();
    assert!(t.stance()[0]);
    assert_eq!(
        (t.x_b()[0], t.theta2_cmd()[0], t.theta3()[0]),
        (0.0, 0.0, 0.0)
    );
    assert!((t.x_foot()[0] - x_c).abs() < 1e-15);
    assert!((t.theta2()[0] - x_c.atan2(leg.hip_height)).abs() < 1e-15);
}
