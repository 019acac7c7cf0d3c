//! The bench as a MuJoCo model (MJCF), so that MuJoCo can check the dynamics and users can
//! take the bench to MuJoCo.

use core::fmt::Write;
use std::string::String;

use crate::bench::Bench;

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
/// ±τ_max`) with the back-EMF damping `τ_max/ω0` and the armature on their joints; the rail's
/// viscous friction is the slide's `damping`, its Coulomb friction `frictionloss` (a
/// constraint in MuJoCo, regularised in our model). With `carriage.one_sided` the carriage
/// also slides along +z (joint `y_b`, after `x_b` in `qpos`) above a lower limit at its rest
/// height (MuJoCo's soft limit, our penalty). Angles in radians
/// (`<compiler angle="radian"/>`); integrator `Euler` at [`MJCF_TIMESTEP`].
///
/// ```
/// let xml = dynamics::mjcf(&dynamics::Bench::NOMINAL);
/// assert!(xml.contains(r#"<compiler angle="radian""#));
/// assert!(xml.contains(r#"name="theta3""#));
/// ```
pub fn mjcf(bench: &Bench) -> String {
    let l = &bench.links;
    let (m1, mk, m2, mf) = (l.thigh_mass, l.knee_mass, l.shank_mass, l.foot_mass);
    let (l1, l2, r) = (l.l1, l.l2, l.foot_radius);
    // Thigh body: rod + knee servo; shank body: rod + foot sphere. Inertias about the COM.
    let thigh_mass = m1 + mk;
    let thigh_com = (m1 * l1 / 2.0 + mk * l1) / thigh_mass;
    let thigh_inertia = m1 * l1 * l1 / 3.0 + mk * l1 * l1 - thigh_mass * thigh_com * thigh_com;
    let shank_mass = m2 + mf;
    let shank_com = (m2 * l2 / 2.0 + mf * l2) / shank_mass;
    let shank_inertia =
        m2 * l2 * l2 / 3.0 + mf * l2 * l2 + 0.4 * mf * r * r - shank_mass * shank_com * shank_com;
    let damping = bench.servo_damping();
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
    <position name="hip" joint="theta2" kp="{kp:?}" forcerange="{nt:?} {t:?}"/>
    <position name="knee" joint="theta3" kp="{kp:?}" forcerange="{nt:?} {t:?}"/>
  </actuator>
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
        kp = s.kp,
        nt = -s.torque_limit,
        t = s.torque_limit,
    );
    x
}
