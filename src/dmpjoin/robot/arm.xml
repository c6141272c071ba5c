<!--
  A small SCARA-like writing arm over a table (dmpjoin.robot).

  World frame: metres, z up, the table top is the plane z = 0, the arm's base axis is the
  world z axis through the origin, and at q = 0 the arm points straight along +y.
  Three revolute joints about vertical axes (shoulder, elbow, wrist) place the pen in the
  writing plane; a prismatic joint (pen_lift) raises and lowers the pen.  At pen_lift = 0
  the pen tip (site "tip") touches the table top.

  Every joint has two actuators: a position servo (kp) and a velocity servo (kv), so that
  force = kp (q_ref - q) + kv (qd_ref - qd), a PD law with velocity feed-forward.  The gains
  written here are placeholders: dmpjoin.robot.model.set_servo_gains derives them from the
  joint inertia and a closed-loop bandwidth.  Only the pen tip collides, and only with
  the table.
-->
<mujoco model="dmpjoin_writing_arm">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.0005" integrator="implicitfast" cone="elliptic"/>

  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="2048"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>

  <default>
    <geom contype="0" conaffinity="0"/>
    <joint damping="0.01" limited="true"/>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512"
             rgb1="0.93 0.93 0.90" rgb2="0.88 0.88 0.85"/>
    <material name="paper" texture="grid" texrepeat="16 14" reflectance="0.0"/>
    <material name="metal" rgba="0.55 0.58 0.62 1" specular="0.4"/>
    <material name="link1" rgba="0.20 0.40 0.70 1" specular="0.3"/>
    <material name="link2" rgba="0.25 0.55 0.80 1" specular="0.3"/>
    <material name="link3" rgba="0.35 0.70 0.90 1" specular="0.3"/>
    <material name="pen" rgba="0.85 0.25 0.20 1" specular="0.2"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0.1 0.2 1.2" dir="0 0 -1" diffuse="0.6 0.6 0.6" castshadow="true"/>
    <geom name="table" type="box" pos="0 0.2 -0.01" size="0.42 0.36 0.01" material="paper"
          contype="1" conaffinity="1" friction="0.2 0.005 0.0001"/>
    <geom name="base" type="cylinder" pos="0 0 0.06" size="0.045 0.06" material="metal"/>

    <body name="link1" pos="0 0 0.12" gravcomp="1">
      <joint name="shoulder" type="hinge" axis="0 0 1" range="-170 170" armature="0.02"/>
      <inertial pos="0 0.09 0" mass="0.8" diaginertia="0.003 0.003 0.0004"/>
      <geom type="cylinder" fromto="0 0 -0.015 0 0 0.015" size="0.03" material="metal"/>
      <geom type="capsule" fromto="0 0 0 0 0.2 0" size="0.016" material="link1"/>

      <body name="link2" pos="0 0.2 -0.03" gravcomp="1">
        <joint name="elbow" type="hinge" axis="0 0 1" range="-150 150" armature="0.01"/>
        <inertial pos="0 0.07 0" mass="0.4" diaginertia="0.001 0.001 0.0001"/>
        <geom type="cylinder" fromto="0 0 -0.012 0 0 0.012" size="0.022" material="metal"/>
        <geom type="capsule" fromto="0 0 0 0 0.15 0" size="0.012" material="link2"/>

        <body name="link3" pos="0 0.15 -0.025" gravcomp="1">
          <joint name="wrist" type="hinge" axis="0 0 1" range="-150 150" armature="0.002"/>
          <inertial pos="0 0.03 0" mass="0.12" diaginertia="0.0001 0.0001 0.00002"/>
          <geom type="cylinder" fromto="0 0 -0.01 0 0 0.01" size="0.016" material="metal"/>
          <geom type="capsule" fromto="0 0 0 0 0.05 0" size="0.009" material="link3"/>
          <geom type="cylinder" fromto="0 0.05 -0.012 0 0.05 0.03" size="0.011" material="metal"/>

          <body name="pen" pos="0 0.05 0" gravcomp="1">
            <joint name="pen_lift" type="slide" axis="0 0 1" range="-0.004 0.03"
                   armature="0.01" damping="0.1"/>
            <inertial pos="0 0 -0.02" mass="0.03" diaginertia="1e-5 1e-5 1e-6"/>
            <geom type="capsule" fromto="0 0 0.04 0 0 -0.058" size="0.004" material="pen"/>
            <geom type="capsule" fromto="0 0 -0.058 0 0 -0.0625" size="0.0022" material="pen"/>
            <geom name="tip" type="sphere" pos="0 0 -0.0635" size="0.0015" material="pen"
                  contype="1" conaffinity="1" friction="0.2 0.005 0.0001" condim="3"
                  solref="0.004 1" solimp="0.95 0.99 0.0002"/>
            <site name="tip" pos="0 0 -0.065" size="0.001" rgba="0.1 0.1 0.1 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="shoulder_p" joint="shoulder" kp="100" forcerange="-40 40"/>
    <position name="elbow_p" joint="elbow" kp="100" forcerange="-20 20"/>
    <position name="wrist_p" joint="wrist" kp="10" forcerange="-5 5"/>
    <position name="pen_lift_p" joint="pen_lift" kp="100" forcerange="-20 20"/>
    <velocity name="shoulder_v" joint="shoulder" kv="1" forcerange="-40 40"/>
    <velocity name="elbow_v" joint="elbow" kv="1" forcerange="-20 20"/>
    <velocity name="wrist_v" joint="wrist" kv="0.1" forcerange="-5 5"/>
    <velocity name="pen_lift_v" joint="pen_lift" kv="1" forcerange="-20 20"/>
  </actuator>
</mujoco>
