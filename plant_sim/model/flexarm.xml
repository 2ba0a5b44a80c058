<!--
  flexarm plant: planar 3R arm on a flexible base (a base mass on a spring translating
  along x), after Hara, Nenchev, Sun, Sato, "Momentum Conserving Path Tracking Through
  Dynamic Singularities With a Flexible-Base Redundant Manipulator", Fig. 1 and Table I.
  Independent of the controller's hand-derived model (firmware/.../model.hpp): MuJoCo
  builds the dynamics from the body tree below. See docs/plant.md.

  Reading of Table I (docs/interpretation.md, "Table I"):
    link j is a rod of mass m(2j-1) with its CoM at l_gj from joint j, plus a point mass
    m(2j) at its distal end (the next joint's motor; m6 is a tip mass). I_j is the total
    inertia of link j about joint j, used as given. Link j is one rigid body:
      M_j  = m(2j-1) + m(2j)
      c_j  = (m(2j-1) l_gj + m(2j) l_j) / M_j        (CoM distance from joint j)
      Ic_j = I_j - M_j c_j^2                         (about the CoM, parallel axis)
    Numbers below are those expressions evaluated in IEEE double and printed with 17
    significant digits.

  Coordinates: generalized coordinates (x_b, q1, q2, q3) = qpos[0..3].
    x_b: base deflection along world +x (slider), spring rest position 0.
    q1: link 1 angle from +x, counter-clockwise (hinge about +z); q2, q3 relative.
    Joint 1 sits on the base body at (x_b, 0, 0). The plane of motion is horizontal:
    no gravity. Contacts are disabled; geoms are for visualisation only
    (contype=0 conaffinity=0) and carry no mass (inertiafromgeom="false", every body
    has an explicit <inertial>).
  Integration: RK4, timestep 1e-4 s (10 kHz). Joint damping and the base spring are
  MuJoCo passive forces (qfrc_passive), explicit under RK4.
  Actuation: one motor per hinge, gear 1, unlimited: ctrl[i] is the torque on q(i+1), Nm.
-->
<mujoco model="flexarm">
  <compiler angle="radian" inertiafromgeom="false"/>

  <!-- timestep: 10 kHz plant rate (paper Sec. IV: 1 kHz control, plant integrated finer).
       gravity off: the arm moves in a horizontal plane (paper Fig. 1). -->
  <option timestep="1e-4" integrator="RK4" gravity="0 0 0">
    <flag contact="disable" energy="enable"/>
  </option>

  <visual>
    <global offwidth="1280" offheight="960"/>
  </visual>

  <default>
    <geom contype="0" conaffinity="0" group="1"/>
    <joint limited="false" armature="0" frictionloss="0"/>
    <motor ctrllimited="false" gear="1"/>
  </default>

  <asset>
    <material name="base" rgba="0.5 0.5 0.55 1"/>
    <material name="link" rgba="0.2 0.45 0.8 1"/>
    <material name="motor" rgba="0.85 0.35 0.2 1"/>
    <material name="tip" rgba="0.9 0.8 0.1 1"/>
    <material name="rail" rgba="0.3 0.3 0.3 0.5"/>
  </asset>

  <worldbody>
    <light name="top" pos="0 0 1.5" dir="0 0 -1" directional="true"/>
    <camera name="top" pos="0.12 0.05 0.9" xyaxes="1 0 0 0 1 0"/>
    <!-- the rail the base slides on (visual only) -->
    <geom name="rail" type="box" pos="0 0 -0.02" size="0.15 0.01 0.002" material="rail"/>

    <body name="base" pos="0 0 0">
      <!-- Base translation along x. Table I: k_b = 191 N/m, d_b = 0.33 Ns/m. -->
      <joint name="base_x" type="slide" axis="1 0 0" pos="0 0 0"
             stiffness="191" springref="0" damping="0.33"/>
      <!-- Table I: m_b = 0.4 kg. The base only translates, so its rotational inertia
           never enters the dynamics; a small valid value is given. -->
      <inertial pos="0 0 0" mass="0.4" diaginertia="1e-4 1e-4 1e-4"/>
      <geom name="base" type="box" size="0.03 0.03 0.01" pos="0 0 -0.01" material="base"/>

      <body name="link1" pos="0 0 0">
        <!-- q1: from +x, CCW. Sec. IV.C: joint damping D_m = 0.05 Nms/rad. -->
        <joint name="q1" type="hinge" axis="0 0 1" pos="0 0 0" damping="0.05"/>
        <!-- Table I: m1 = 0.025 kg (rod, CoM at l_g1 = 0.05 m), m2 = 0.285 kg at
             l_1 = 0.1 m, I_1 = 0.0135 kgm^2 about joint 1.
             M1 = 0.31 kg; c1 = (0.025*0.05 + 0.285*0.1)/0.31 = 0.09596774193548387 m;
             Ic1 = 0.0135 - 0.31*c1^2 = 0.010644959677419356 kgm^2 (about z).
             Only Izz enters (hinges about z); Ixx = Iyy = Izz keeps the tensor valid. -->
        <inertial pos="0.09596774193548387 0 0" mass="0.31"
                  diaginertia="0.010644959677419356 0.010644959677419356 0.010644959677419356"/>
        <geom name="link1" type="capsule" fromto="0 0 0 0.1 0 0" size="0.006" material="link"/>
        <geom name="motor2" type="cylinder" pos="0.1 0 0" size="0.014 0.008" material="motor"/>

        <body name="link2" pos="0.1 0 0">
          <!-- q2: relative to link 1; l_1 = 0.1 m, Table I. D_m = 0.05 Nms/rad. -->
          <joint name="q2" type="hinge" axis="0 0 1" pos="0 0 0" damping="0.05"/>
          <!-- Table I: m3 = 0.025 kg (rod, l_g2 = 0.05 m), m4 = 0.285 kg at l_2 = 0.1 m,
               I_2 = 0.0135 kgm^2. M2 = 0.31 kg; c2 = 0.09596774193548387 m;
               Ic2 = 0.010644959677419356 kgm^2. -->
          <inertial pos="0.09596774193548387 0 0" mass="0.31"
                    diaginertia="0.010644959677419356 0.010644959677419356 0.010644959677419356"/>
          <geom name="link2" type="capsule" fromto="0 0 0 0.1 0 0" size="0.005" material="link"/>
          <geom name="motor3" type="cylinder" pos="0.1 0 0" size="0.012 0.007" material="motor"/>

          <body name="link3" pos="0.1 0 0">
            <!-- q3: relative to link 2; l_2 = 0.1 m, Table I. D_m = 0.05 Nms/rad. -->
            <joint name="q3" type="hinge" axis="0 0 1" pos="0 0 0" damping="0.05"/>
            <!-- Table I: m5 = 0.025 kg (rod, l_g3 = 0.05 m), m6 = 0.095 kg tip mass at
                 l_3 = 0.1 m, I_3 = 0.00307 kgm^2. M3 = 0.12 kg;
                 c3 = (0.025*0.05 + 0.095*0.1)/0.12 = 0.08958333333333336 m;
                 Ic3 = 0.00307 - 0.12*c3^2 = 0.002106979166666666 kgm^2. -->
            <inertial pos="0.08958333333333336 0 0" mass="0.12"
                      diaginertia="0.002106979166666666 0.002106979166666666 0.002106979166666666"/>
            <geom name="link3" type="capsule" fromto="0 0 0 0.1 0 0" size="0.004" material="link"/>
            <geom name="tipmass" type="sphere" pos="0.1 0 0" size="0.008" material="tip"/>
            <!-- end tip: l_3 = 0.1 m from joint 3, Table I -->
            <site name="tip" pos="0.1 0 0" size="0.004"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- joint torques, Nm (the plant library may also write qfrc_applied; it uses ctrl) -->
    <motor name="tau1" joint="q1"/>
    <motor name="tau2" joint="q2"/>
    <motor name="tau3" joint="q3"/>
  </actuator>

  <keyframe>
    <!-- paper Sec. IV.C initial configuration q = [0 20 20] deg, base at rest at 0 -->
    <key name="q0" qpos="0 0 0.3490658503988659 0.3490658503988659"/>
  </keyframe>
</mujoco>
