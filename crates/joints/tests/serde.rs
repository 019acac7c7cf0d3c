//! The serde form of the joint vocabulary: what every file format of cpgwalk writes.
#![cfg(feature = "serde")]

use joints::{Joint, JointAngles, Joints};

#[test]
fn joints_are_a_map_of_hip_and_knee() {
    let angles = JointAngles::new(0.1, -0.25);
    let text = serde_json::to_string(&angles).unwrap();
    assert_eq!(text, r#"{"hip":0.1,"knee":-0.25}"#);
    assert_eq!(serde_json::from_str::<JointAngles>(&text).unwrap(), angles);
    let nested = Joints::new([1u8, 2], [3, 4]);
    assert_eq!(
        serde_json::to_string(&nested).unwrap(),
        r#"{"hip":[1,2],"knee":[3,4]}"#
    );
}

#[test]
fn joints_serialise_by_name() {
    for joint in Joint::ALL {
        let text = serde_json::to_string(&joint).unwrap();
        assert_eq!(text, format!("\"{}\"", joint.name()));
        assert_eq!(serde_json::from_str::<Joint>(&text).unwrap(), joint);
    }
}
