//! The bench as a MuJoCo model (MJCF), so that MuJoCo can check the dynamics and users can
//! take the bench to MuJoCo.

use core::fmt::Write;
use std::string::String;

use crate::bench::Bench;
use crate::step::DynamicsError;

/// The two composite bodies of a leg: the thigh (rod + knee servo) and the shank (rod + foot
/// sphere), their masses, centres of mass along the link and inertias about the centre.
struct Bodies {
    thigh_mass: f64,
    thigh_com: f64,
    thigh_inertia: f64,
    shank_mass: f64,
    shank_com: f64,
    shank_inertia: f64,
}

impl Bodies {
    fn of(bench: &Bench) -> Self {
        let l = &bench.links;
        let (m1, mk, m2, mf) = (l.thigh_mass, l.knee_mass, l.shank_mass, l.foot_mass);
        let (l1, l2, r) = (l.l1, l.l2, l.foot_radius);
        let thigh_mass = m1 + mk;
        let thigh_com = (m1 * l1 / 2.0 + mk * l1) / thigh_mass;
        let shank_mass = m2 + mf;
        let shank_com = (m2 * l2 / 2.0 + mf * l2) / shank_mass;
        Self {
            thigh_mass,
            thigh_com,
            thigh_inertia: m1 * l1 * l1 / 3.0 + mk * l1 * l1 - thigh_mass * thigh_com * thigh_com,
            shank_mass,
            shank_com,
            shank_inertia: m2 * l2 * l2 / 3.0 + mf * l2 * l2 + 0.4 * mf * r * r
                - shank_mass * shank_com * shank_com,
        }
    }
}

/// The `timestep` the exported model declares (s); MuJoCo's `Euler` integrator at this step
/// is the scheme [`DynamicLeg`](crate::DynamicLeg) uses in flight.
pub const MJCF_TIMESTEP: f64 = 1e-3;

/// The bench as an MJCF model.
///
/// Our plane `(x, y)` is MuJoCo's `(x, z)`, gravity along −z. Joints, in `qpos` order:
/// `x_b` (slide along +x), `theta2` (hinge about −y, so a positive angle swings the thigh
/// toward +x), `theta3` (hinge about +y, so a positive flexion swings the shank backward, its
/// angle from the vertical being `θ2 − θ3`). Each body carries one `<inertial>` with the
/// exact composite mass, centre of mass and inertia of the model; only the foot sphere
/// collides, with the plane `z = −r`. The servos are `position` actuators (`kp`, `forcerange
/// ±τ_max`, each at its joint's strength) with the back-EMF damping `τ_max/ω0` and the armature on their joints; the rail's
/// viscous friction is the slide's `damping`, its Coulomb friction `frictionloss` (a
/// constraint in MuJoCo, regularised in our model). With `carriage.one_sided` the carriage
/// also slides along +z (joint `y_b`, after `x_b` in `qpos`) above a lower limit at its rest
/// height (MuJoCo's soft limit, our penalty). A `contact.fsr_gain` other than 1 (a sensor,
/// which MuJoCo has none of) is the `<custom>` number `fsr_gain`, which the MuJoCo bench's
/// FSRs read. Angles in radians
/// (`<compiler angle="radian"/>`); integrator `Euler` at [`MJCF_TIMESTEP`].
///
/// Of the servo and rail effects, MuJoCo expresses the servo latency: a `servo.latency`
/// above 0 is each actuator's `delay` (with the `nsample` history it needs; MuJoCo holds the
/// control it was given that long, to its own step; MuJoCo 4.2 loads it, versions without
/// actuator delays refuse the attribute). The rest is not exported: a position actuator
/// has no deadband and rigid gears (no backlash), and the slide's `frictionloss` is a dry
/// friction whose breakaway equals its sliding force, so the export keeps
/// `carriage.coulomb` there and leaves out `carriage.static` and `carriage.stribeck_speed`
/// (the MuJoCo bench's effects file has its own Stribeck rail, `docs/mujoco-bench.md`).
///
/// ```
/// let xml = dynamics::mjcf(&dynamics::Bench::NOMINAL);
/// assert!(xml.contains(r#"<compiler angle="radian""#));
/// assert!(xml.contains(r#"name="theta3""#));
/// ```
pub fn mjcf(bench: &Bench) -> String {
    let l = &bench.links;
    let (l1, l2, r) = (l.l1, l.l2, l.foot_radius);
    let Bodies {
        thigh_mass,
        thigh_com,
        thigh_inertia,
        shank_mass,
        shank_com,
        shank_inertia,
    } = Bodies::of(bench);
    let damping = bench.servo_damping();
    let drive = bench.servo_drive();
    let s = &bench.servo;
    let c = &bench.carriage;
    let mu = bench.contact.friction;
    let mut x = String::new();
    // Writing to a String cannot fail.
    let _ = write!(
        x,
        r#"<mujoco model="cpgwalk-bench">
  <!-- Exported by cpgwalk (crates/dynamics): our plane (x, y) is MuJoCo's (x, z). -->
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{MJCF_TIMESTEP:?}" gravity="0 0 {gz:?}" integrator="Euler"/>
  <worldbody>
    <geom name="ground" type="plane" pos="0 0 {ground:?}" size="5 1 0.1" friction="{mu:?} 0.005 0.0001"/>
    <body name="carriage" pos="0 0 {hh:?}">
      <joint name="x_b" type="slide" axis="1 0 0" damping="{cv:?}" frictionloss="{cc:?}"/>{lift}
      <inertial pos="0 0 0" mass="{mc:?}" diaginertia="1e-4 1e-4 1e-4"/>
      <geom type="box" size="0.03 0.02 0.01" contype="0" conaffinity="0"/>
      <body name="thigh">
        <joint name="theta2" type="hinge" axis="0 -1 0" range="{h0:?} {h1:?}" damping="{damping:?}" armature="{arm:?}"/>
        <inertial pos="0 0 {tc:?}" mass="{tm:?}" diaginertia="{ti:?} {ti:?} {ti:?}"/>
        <geom type="capsule" fromto="0 0 0 0 0 {nl1:?}" size="0.005" contype="0" conaffinity="0"/>
        <body name="shank" pos="0 0 {nl1:?}">
          <joint name="theta3" type="hinge" axis="0 1 0" range="{k0:?} {k1:?}" damping="{damping:?}" armature="{arm:?}"/>
          <inertial pos="0 0 {sc:?}" mass="{sm:?}" diaginertia="{si:?} {si:?} {si:?}"/>
          <geom type="capsule" fromto="0 0 0 0 0 {nl2:?}" size="0.004" contype="0" conaffinity="0"/>
          <geom name="foot" type="sphere" pos="0 0 {nl2:?}" size="{r:?}" friction="{mu:?} 0.005 0.0001"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="hip" joint="theta2" kp="{kp_hip:?}" forcerange="{nt_hip:?} {t_hip:?}"{delay}/>
    <position name="knee" joint="theta3" kp="{kp_knee:?}" forcerange="{nt_knee:?} {t_knee:?}"{delay}/>
  </actuator>{custom}
</mujoco>
"#,
        lift = if c.one_sided {
            "\n      <joint name=\"y_b\" type=\"slide\" axis=\"0 0 1\" range=\"0 1\"/>"
        } else {
            ""
        },
        gz = -bench.gravity,
        ground = -r,
        hh = l.hip_height,
        cv = c.viscous,
        cc = c.coulomb,
        mc = c.mass,
        h0 = l.hip_range[0],
        h1 = l.hip_range[1],
        k0 = l.knee_range[0],
        k1 = l.knee_range[1],
        arm = s.armature,
        tc = -thigh_com,
        tm = thigh_mass,
        ti = thigh_inertia,
        nl1 = -l1,
        sc = -shank_com,
        sm = shank_mass,
        si = shank_inertia,
        nl2 = -l2,
        kp_hip = drive[0].0,
        nt_hip = -drive[0].1,
        t_hip = drive[0].1,
        kp_knee = drive[1].0,
        nt_knee = -drive[1].1,
        t_knee = drive[1].1,
        custom = fsr_gain_numeric(bench),
        delay = delay_attributes(bench),
    );
    x
}

/// The servo latency as an actuator's `delay` and `nsample` attributes (the history buffer
/// holds the controls of the delay's steps and two more); nothing without latency, so the
/// nominal export is unchanged.
fn delay_attributes(bench: &Bench) -> String {
    let delay = bench.servo.latency;
    if delay == 0.0 {
        return String::new();
    }
    // The latency is at most 0.1 s, 100 steps of the export's 1 ms.
    let samples = libm::ceil(delay / MJCF_TIMESTEP) as u32 + 2;
    let mut x = String::new();
    let _ = write!(x, r#" delay="{delay:?}" nsample="{samples}""#);
    x
}

/// The foot sensors' gain as an MJCF `<custom>` number named `fsr_gain`, which the MuJoCo
/// bench's FSRs read (MuJoCo has no force sensor of its own); nothing at the nominal gain 1,
/// so the nominal export is unchanged.
fn fsr_gain_numeric(bench: &Bench) -> String {
    let gain = bench.contact.fsr_gain;
    if gain == 1.0 {
        return String::new();
    }
    let mut x = String::new();
    let _ = write!(
        x,
        "\n  <custom>\n    <numeric name=\"fsr_gain\" data=\"{gain:?}\"/>\n  </custom>"
    );
    x
}

/// Two legs of the bench on one carriage as an MJCF model, the hips at `hip_x` along the
/// carriage (the model of [`TwoLegDynamicsLanes`](crate::TwoLegDynamicsLanes)).
///
/// As [`mjcf`], with one slide `x_b` for the carriage and each leg's bodies under it at its
/// hip offset, the joints and actuators named by the leg's number: `qpos` is `(x_b,
/// theta2_1, theta3_1, theta2_2, theta3_2)`, the actuators `hip_1, knee_1, hip_2, knee_2`,
/// the feet `foot_1`, `foot_2`. The feet collide with the ground only, not with each other
/// (`conaffinity="0"` on the feet: a geom pair collides when either's `contype` meets the
/// other's `conaffinity`).
///
/// # Errors
/// [`DynamicsError::OneSidedTwoLegs`] for the one-sided rail and [`DynamicsError::HipX`]
/// for a non-finite offset, as the model refuses them.
///
/// ```
/// let xml = dynamics::mjcf_two_legs(&dynamics::Bench::NOMINAL, [0.06, -0.06]).unwrap();
/// assert!(xml.contains(r#"name="theta3_2""#) && xml.contains(r#"pos="-0.06 0 0""#));
/// ```
pub fn mjcf_two_legs(bench: &Bench, hip_x: [f64; 2]) -> Result<String, DynamicsError> {
    if bench.carriage.one_sided {
        return Err(DynamicsError::OneSidedTwoLegs);
    }
    if let Some(&value) = hip_x.iter().find(|x| !x.is_finite()) {
        return Err(DynamicsError::HipX { value });
    }
    let l = &bench.links;
    let (l1, l2, r) = (l.l1, l.l2, l.foot_radius);
    let b = Bodies::of(bench);
    let damping = bench.servo_damping();
    let drive = bench.servo_drive();
    let s = &bench.servo;
    let c = &bench.carriage;
    let mu = bench.contact.friction;
    let mut legs = String::new();
    let mut actuators = String::new();
    for (i, x) in hip_x.iter().enumerate() {
        let n = i + 1;
        let _ = write!(
            legs,
            r#"
      <body name="thigh_{n}" pos="{x:?} 0 0">
        <joint name="theta2_{n}" type="hinge" axis="0 -1 0" range="{h0:?} {h1:?}" damping="{damping:?}" armature="{arm:?}"/>
        <inertial pos="0 0 {tc:?}" mass="{tm:?}" diaginertia="{ti:?} {ti:?} {ti:?}"/>
        <geom type="capsule" fromto="0 0 0 0 0 {nl1:?}" size="0.005" contype="0" conaffinity="0"/>
        <body name="shank_{n}" pos="0 0 {nl1:?}">
          <joint name="theta3_{n}" type="hinge" axis="0 1 0" range="{k0:?} {k1:?}" damping="{damping:?}" armature="{arm:?}"/>
          <inertial pos="0 0 {sc:?}" mass="{sm:?}" diaginertia="{si:?} {si:?} {si:?}"/>
          <geom type="capsule" fromto="0 0 0 0 0 {nl2:?}" size="0.004" contype="0" conaffinity="0"/>
          <geom name="foot_{n}" type="sphere" pos="0 0 {nl2:?}" size="{r:?}" friction="{mu:?} 0.005 0.0001" contype="1" conaffinity="0"/>
        </body>
      </body>"#,
            h0 = l.hip_range[0],
            h1 = l.hip_range[1],
            k0 = l.knee_range[0],
            k1 = l.knee_range[1],
            arm = s.armature,
            tc = -b.thigh_com,
            tm = b.thigh_mass,
            ti = b.thigh_inertia,
            nl1 = -l1,
            sc = -b.shank_com,
            sm = b.shank_mass,
            si = b.shank_inertia,
            nl2 = -l2,
        );
        let _ = write!(
            actuators,
            r#"
    <position name="hip_{n}" joint="theta2_{n}" kp="{kp_hip:?}" forcerange="{nt_hip:?} {t_hip:?}"{delay}/>
    <position name="knee_{n}" joint="theta3_{n}" kp="{kp_knee:?}" forcerange="{nt_knee:?} {t_knee:?}"{delay}/>"#,
            kp_hip = drive[0].0,
            nt_hip = -drive[0].1,
            t_hip = drive[0].1,
            kp_knee = drive[1].0,
            nt_knee = -drive[1].1,
            t_knee = drive[1].1,
            delay = delay_attributes(bench),
        );
    }
    let mut x = String::new();
    let _ = write!(
        x,
        r#"<mujoco model="cpgwalk-bench-two-legs">
  <!-- Exported by cpgwalk (crates/dynamics): our plane (x, y) is MuJoCo's (x, z). -->
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{MJCF_TIMESTEP:?}" gravity="0 0 {gz:?}" integrator="Euler"/>
  <worldbody>
    <geom name="ground" type="plane" pos="0 0 {ground:?}" size="5 1 0.1" friction="{mu:?} 0.005 0.0001" contype="1" conaffinity="1"/>
    <body name="carriage" pos="0 0 {hh:?}">
      <joint name="x_b" type="slide" axis="1 0 0" damping="{cv:?}" frictionloss="{cc:?}"/>
      <inertial pos="0 0 0" mass="{mc:?}" diaginertia="1e-4 1e-4 1e-4"/>
      <geom type="box" size="0.03 0.02 0.01" contype="0" conaffinity="0"/>{legs}
    </body>
  </worldbody>
  <actuator>{actuators}
  </actuator>{custom}
</mujoco>
"#,
        custom = fsr_gain_numeric(bench),
        gz = -bench.gravity,
        ground = -r,
        hh = l.hip_height,
        cv = c.viscous,
        cc = c.coulomb,
        mc = c.mass,
    );
    Ok(x)
}
