<mujoco model="tramway2000 body">
  <!--
    The Tramway 2000 without its two bogie model assets: the body tree, the annotations and
    everything else of tramway2000.xml, included by tramway2000.xml and scene.xml. The assets
    <model name="bas2000"/> and <model name="b4x4"/> that its <attach> elements use are
    declared by the including file: MuJoCo 4.0 resolves a model asset's relative path inside
    an included file against a doubled folder when the main file is given by a relative path
    (models/tramway2000/models/bas2000/...), so no included file names a file.
  -->
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.001"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="150" elevation="-15" offwidth="1920" offheight="1080"/>
  </visual>

  <default>
    <default class="carbody">
      <geom contype="0" conaffinity="0" group="2" density="0"/>
      <joint damping="0"/>
    </default>
  </default>

  <asset>
    <material name="carbody" rgba="0.85 0.85 0.8 0.15"/>
    <material name="carbody_end" rgba="0.9 0.75 0.2 0.15"/>
  </asset>

  <worldbody>
    <body name="middle_carbody" pos="0 0 1.0" childclass="carbody">
      <joint name="middle_carbody_x" type="slide" axis="1 0 0"/>
      <joint name="middle_carbody_y" type="slide" axis="0 1 0"/>
      <joint name="middle_carbody_z" type="slide" axis="0 0 1"/>
      <joint name="middle_carbody_yaw" type="hinge" axis="0 0 1"/>
      <joint name="middle_carbody_pitch" type="hinge" axis="0 1 0"/>
      <joint name="middle_carbody_roll" type="hinge" axis="1 0 0"/>
      <!-- box 5.8 x 2.3 x 2.9 m, 7.0 t (assumed) -->
      <inertial pos="0 0 0.5" mass="7000" diaginertia="7992 24529 22709"/>
      <geom name="middle_carbody_shell" type="box" pos="0 0 0.8" size="2.9 1.15 1.45"
        material="carbody"/>
      <site name="middle_carbody_centre" pos="0 0 0.5"/>
      <frame pos="0 0 -1.0">
        <attach model="b4x4" body="frame" prefix="middle_bogie_"/>
      </frame>

      <!-- Front articulation C1: yaw only (pitch and roll held by the articulation). -->
      <body name="front_carbody" pos="2.9 0 0">
        <joint name="front_carbody_yaw" type="hinge" axis="0 0 1" damping="5e4"/>
        <site name="C1" pos="0 0 0"/>
        <!-- box 8.5 x 2.3 x 2.9 m, 9.5 t, centre of mass 4.5 m ahead of C1 (assumed) -->
        <inertial pos="4.5 0 0.5" mass="9500" diaginertia="9500 62000 61000"/>
        <geom name="front_carbody_shell" type="box" pos="4.25 0 0.8" size="4.25 1.15 1.45"
          material="carbody_end"/>
        <site name="front_carbody_centre" pos="4.5 0 0.5"/>
        <frame pos="6.5 0 -1.0">
          <attach model="bas2000" body="crossbeam" prefix="front_bogie_"/>
        </frame>
      </body>

      <!-- Rear articulation C2: yaw and pitch. The rear carbody's frame is turned 180 deg about z,
           so its BAS 2000 is mounted in the opposite direction (its front beams lead toward the
           rear end of the vehicle). -->
      <body name="rear_carbody" pos="-2.9 0 0" euler="0 0 3.141592653589793">
        <joint name="rear_carbody_yaw" type="hinge" axis="0 0 1" damping="5e4"/>
        <joint name="rear_carbody_pitch" type="hinge" axis="0 1 0"/>
        <site name="C2" pos="0 0 0"/>
        <inertial pos="4.5 0 0.5" mass="9500" diaginertia="9500 62000 61000"/>
        <geom name="rear_carbody_shell" type="box" pos="4.25 0 0.8" size="4.25 1.15 1.45"
          material="carbody_end"/>
        <site name="rear_carbody_centre" pos="4.5 0 0.5"/>
        <frame pos="6.5 0 -1.0">
          <attach model="bas2000" body="crossbeam" prefix="rear_bogie_"/>
        </frame>
      </body>
    </body>
  </worldbody>

  <!-- Wheel/rail annotations of the 12 wheels (those the attached files carry are copied with a
       prefix in front of "wheelrail:", so they are not read). The rear bogie is reversed: its
       bogie-left wheels run on the right rail and use the sites turned 180 deg (*_frozen_rev),
       whose x points forward and y left in the vehicle frame. -->
  <custom>
    <text name="wheelrail:wheel:front_FL" data="site=front_bogie_FL_wheel_frozen body=front_bogie_FL_wheel side=left profile=cylinder r0=0.34 mu=0.3 flange=-0.0394"/>
    <text name="wheelrail:wheel:front_FR" data="site=front_bogie_FR_wheel_frozen body=front_bogie_FR_wheel side=right profile=cylinder r0=0.34 mu=0.3 flange=-0.0394"/>
    <text name="wheelrail:wheel:front_RL" data="site=front_bogie_RL_wheel_frozen body=front_bogie_RL_wheel side=left profile=cylinder r0=0.34 mu=0.3 flange=-0.0394"/>
    <text name="wheelrail:wheel:front_RR" data="site=front_bogie_RR_wheel_frozen body=front_bogie_RR_wheel side=right profile=cylinder r0=0.34 mu=0.3 flange=-0.0394"/>
    <text name="wheelrail:wheel:middle_W1L" data="site=middle_bogie_W1_left_frozen body=middle_bogie_W1_axle side=left profile=S1002 r0=0.34 mu=0.3"/>
    <text name="wheelrail:wheel:middle_W1R" data="site=middle_bogie_W1_right_frozen body=middle_bogie_W1_axle side=right profile=S1002 r0=0.34 mu=0.3"/>
    <text name="wheelrail:wheel:middle_W2L" data="site=middle_bogie_W2_left_frozen body=middle_bogie_W2_axle side=left profile=S1002 r0=0.34 mu=0.3"/>
    <text name="wheelrail:wheel:middle_W2R" data="site=middle_bogie_W2_right_frozen body=middle_bogie_W2_axle side=right profile=S1002 r0=0.34 mu=0.3"/>
    <text name="wheelrail:wheel:rear_FL" data="site=rear_bogie_FL_wheel_frozen_rev body=rear_bogie_FL_wheel side=right profile=cylinder r0=0.34 mu=0.3 flange=-0.0394"/>
    <text name="wheelrail:wheel:rear_FR" data="site=rear_bogie_FR_wheel_frozen_rev body=rear_bogie_FR_wheel side=left profile=cylinder r0=0.34 mu=0.3 flange=-0.0394"/>
    <text name="wheelrail:wheel:rear_RL" data="site=rear_bogie_RL_wheel_frozen_rev body=rear_bogie_RL_wheel side=right profile=cylinder r0=0.34 mu=0.3 flange=-0.0394"/>
    <text name="wheelrail:wheel:rear_RR" data="site=rear_bogie_RR_wheel_frozen_rev body=rear_bogie_RR_wheel side=left profile=cylinder r0=0.34 mu=0.3 flange=-0.0394"/>
  </custom>
</mujoco>
