<!--
  A Franka Emika Panda holding a pen (dmpjoin.robot), written for dmpjoin from published data.

  World frame: metres, z up, the robot's base (link0) stands on the plane z = 0 at the origin
  and faces +x.  Kinematics: Franka's documented modified Denavit-Hartenberg parameters
  (Craig convention: a_{i-1}, d_i, alpha_{i-1}):

      joint  a (m)    d (m)   alpha (rad)
        1    0        0.333   0
        2    0        0       -pi/2
        3    0        0.316    pi/2
        4    0.0825   0        pi/2
        5   -0.0825   0.384   -pi/2
        6    0        0        pi/2
        7    0.088    0        pi/2
     flange  0        0.107    0

  so body i sits at pos = (a, -d sin alpha, d cos alpha), quat = (cos alpha/2, sin alpha/2, 0, 0)
  in body i-1, and rotates about its own z axis.  Joint ranges: Franka's documented joint
  position limits (rad).  Link masses, centres of mass and inertia tensors (about the centre
  of mass, Ixx Iyy Izz Ixy Ixz Iyz): the physically feasible identified set of Gaz, Cognetti,
  Oliva, Robuffo Giordano and De Luca, "Dynamic identification of the Franka Emika Panda robot
  with retrieval of feasible parameters using penalty-based optimization", IEEE RA-L 4(4),
  2019, Tables VIII and IX.  Armature (reflected rotor inertia, not published by Franka) and
  viscous damping are documented estimates: 0.1 kg m^2 and 1 N m s/rad on every joint.

  Torque actuators ("motor", gear 1) clip at Franka's documented torque limits, 87 N m on
  joints 1-4 and 12 N m on joints 5-7.  The velocity limits (2.175 / 2.61 rad/s) are not part
  of MJCF; dmpjoin.robot.panda holds them.  Geometry is simple capsules and cylinders around
  the links.  The pen tip slides with friction 0.1 (an estimate for a felt tip, set on the
  tip's contact pair); no shadows and no reflections, which software (EGL) rendering would
  make slow.

  The pen: a 100 g aluminium holder screwed to the flange (a cylinder, r = 20 mm, 70 mm long)
  holds a 10 g pen on a sprung slide along the flange's z axis (joint "pen_spring": 7500 N/m,
  preloaded to 1.5 N at its rest position 0, extending 0.2 mm when free; damping 17 N s/m,
  near critical), as spring-loaded pen holders for robots and plotters do.  The site "tip" on
  the holder marks where the pen tip is at rest (140 mm beyond the flange): the inverse
  kinematics and the controller place it; the site "pen_tip" is the pen's actual tip, the
  centre of its contact sphere "tip".  Only the tip sphere is meant to touch the writing
  surface: the links and the holder (conaffinity 2) would touch it too if they hit it, which
  the inverse kinematics' collision avoidance prevents; the pen's own geoms never collide.
  dmpjoin.robot.panda.panda_xml inserts the surface geom (dmpjoin.robot.surfaces) where the
  comment SURFACE is, and the tip's contact with it (dmpjoin.robot.panda.PEN_CONTACT, an
  explicit contact pair, its parameters in one place) where the comment PEN CONTACT is.
-->
<mujoco model="dmpjoin_panda_pen">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0005" integrator="implicitfast" cone="elliptic" impratio="1"/>

  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="2048" offsamples="8"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>

  <default>
    <geom contype="0" conaffinity="2"/>
    <joint damping="1" armature="0.1"/>
    <default class="link">
      <geom material="white"/>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512"
             rgb1="0.96 0.96 0.94" rgb2="0.92 0.92 0.90"/>
    <texture name="floor" type="2d" builtin="checker" width="512" height="512"
             rgb1="0.55 0.57 0.60" rgb2="0.50 0.52 0.55"/>
    <material name="paper" texture="grid" texrepeat="12 12" reflectance="0.0"/>
    <material name="floor" texture="floor" texrepeat="8 8"/>
    <material name="white" rgba="0.92 0.92 0.92 1" specular="0.3"/>
    <material name="dark" rgba="0.20 0.20 0.22 1" specular="0.3"/>
    <material name="metal" rgba="0.60 0.62 0.66 1" specular="0.5"/>
    <material name="pen" rgba="0.10 0.20 0.65 1" specular="0.3"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0.4 0.3 1.6" dir="-0.2 -0.1 -1" diffuse="0.6 0.6 0.6"
           castshadow="false"/>
    <geom name="floor" type="plane" pos="0 0 -0.002" size="1.5 1.5 0.01" material="floor"
          conaffinity="0"/>
    <!-- SURFACE -->
    <body name="link0">
      <geom type="cylinder" fromto="0 0 0 0 0 0.14" size="0.075" material="white"/>
      <geom type="cylinder" fromto="-0.06 0 0 -0.06 0 0.03" size="0.09" material="dark"/>
      <body name="link1" pos="0 0 0.333">
        <inertial mass="4.970684" pos="0.003875 0.002081 -0.175"
                  fullinertia="0.70337 0.70661 0.009117 -0.000139 0.006772 0.019169"/>
        <joint name="joint1" axis="0 0 1" range="-2.8973 2.8973"/>
        <geom class="link" type="capsule" fromto="0 0 -0.19 0 0 -0.06" size="0.06"/>
        <body name="link2" quat="0.70710678 -0.70710678 0 0">
          <inertial mass="0.646926" pos="-0.003141 -0.02872 0.003495"
                    fullinertia="0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704"/>
          <joint name="joint2" axis="0 0 1" range="-1.7628 1.7628"/>
          <geom class="link" type="cylinder" fromto="0 0 -0.06 0 0 0.06" size="0.06"/>
          <geom class="link" type="capsule" fromto="0 0 0 0 -0.2 0" size="0.06"/>
          <body name="link3" pos="0 -0.316 0" quat="0.70710678 0.70710678 0 0">
            <inertial mass="3.228604" pos="0.027518 0.039252 -0.066502"
                      fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805"/>
            <joint name="joint3" axis="0 0 1" range="-2.8973 2.8973"/>
            <geom class="link" type="capsule" fromto="0 0 -0.11 0 0 -0.02" size="0.055"/>
            <geom class="link" type="capsule" fromto="0 0 0 0.0825 0 0" size="0.05"/>
            <body name="link4" pos="0.0825 0 0" quat="0.70710678 0.70710678 0 0">
              <inertial mass="3.587895" pos="-0.05317 0.104419 0.027454"
                        fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641"/>
              <joint name="joint4" axis="0 0 1" range="-3.0718 -0.0698"/>
              <geom type="cylinder" fromto="0 0 -0.055 0 0 0.055" size="0.055" material="dark"/>
              <geom class="link" type="capsule" fromto="0 0 0 -0.0825 0.1 0" size="0.05"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="0.70710678 -0.70710678 0 0">
                <inertial mass="1.225946" pos="-0.011953 0.041065 -0.038437"
                          fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229"/>
                <joint name="joint5" axis="0 0 1" range="-2.8973 2.8973"/>
                <geom class="link" type="capsule" fromto="0 0 -0.27 0 0 -0.05" size="0.045"/>
                <geom class="link" type="capsule" fromto="0 0.07 -0.2 0 0.07 -0.06"
                      size="0.03"/>
                <body name="link6" quat="0.70710678 0.70710678 0 0">
                  <inertial mass="1.666555" pos="0.060149 -0.014117 -0.010517"
                            fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341"/>
                  <joint name="joint6" axis="0 0 1" range="-0.0175 3.7525"/>
                  <geom type="cylinder" fromto="0 0 -0.05 0 0 0.03" size="0.05" material="dark"/>
                  <geom class="link" type="capsule" fromto="0 0 0 0.088 0 0" size="0.045"/>
                  <body name="link7" pos="0.088 0 0" quat="0.70710678 0.70710678 0 0">
                    <inertial mass="0.735522" pos="0.010517 -0.004252 0.061597"
                              fullinertia="0.012516 0.010027 0.004815 -0.000428 -0.001196 -0.000741"/>
                    <joint name="joint7" axis="0 0 1" range="-2.8973 2.8973"/>
                    <geom class="link" type="cylinder" fromto="0 0 -0.03 0 0 0.095" size="0.045"/>
                    <geom type="cylinder" fromto="0 0 0.095 0 0 0.107" size="0.032" material="metal"/>
                    <body name="pen" pos="0 0 0.107">
                      <inertial pos="0 0 0.04" mass="0.1" diaginertia="5.1e-5 5.1e-5 2.0e-5"/>
                      <geom name="holder" type="cylinder" fromto="0 0 0 0 0 0.07" size="0.02"
                            material="metal"/>
                      <site name="tip" pos="0 0 0.14" size="0.001" rgba="0.1 0.1 0.1 0"/>
                      <body name="refill">
                        <joint name="pen_spring" type="slide" axis="0 0 1" range="-0.002 0.0003"
                               stiffness="7500" springref="0.0002" damping="17" armature="0"/>
                        <inertial pos="0 0 0.1" mass="0.01" diaginertia="1e-6 1e-6 1e-7"/>
                        <geom name="pen" type="capsule" fromto="0 0 0.07 0 0 0.13" size="0.005"
                              material="pen" conaffinity="0"/>
                        <geom name="pen_cone" type="capsule" fromto="0 0 0.13 0 0 0.137"
                              size="0.0015" material="pen" conaffinity="0"/>
                        <geom name="tip" type="sphere" pos="0 0 0.14" size="0.0008"
                              material="dark" contype="0" conaffinity="0"/>
                        <site name="pen_tip" pos="0 0 0.14" size="0.001" rgba="0.1 0.1 0.1 1"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- PEN CONTACT -->

  <actuator>
    <motor name="joint1" joint="joint1" ctrlrange="-87 87"/>
    <motor name="joint2" joint="joint2" ctrlrange="-87 87"/>
    <motor name="joint3" joint="joint3" ctrlrange="-87 87"/>
    <motor name="joint4" joint="joint4" ctrlrange="-87 87"/>
    <motor name="joint5" joint="joint5" ctrlrange="-12 12"/>
    <motor name="joint6" joint="joint6" ctrlrange="-12 12"/>
    <motor name="joint7" joint="joint7" ctrlrange="-12 12"/>
  </actuator>
</mujoco>
