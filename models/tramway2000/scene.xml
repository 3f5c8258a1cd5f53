<mujoco model="tramway2000 scene">
  <!--
    Tramway 2000 on the curve entry of §1.4.4 (fig. 1.17): 20 m straight, a 15 m clothoid, then a
    tight urban curve of R = 30 m (to the left, no cant), at a constant 5 m/s held on the central
    carbody (wheelrail:drive mode=forward: the least impulsive change of its forward speed each
    step; lateral motion and yaw stay free). The track is drawn by the renderer from the layout.
  -->
  <!-- The bogie model assets are declared here, not in an included file (see
       tramway2000_body.xml); the vehicle is the one of tramway2000.xml. -->
  <asset>
    <model name="bas2000" file="../bas2000/bas2000.xml"/>
    <model name="b4x4" file="../b4x4/b4x4.xml"/>
  </asset>
  <include file="tramway2000_body.xml"/>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.6 0.75 0.9" rgb2="0.95 0.95 1" width="512" height="512"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.45 0.5 0.4"
      rgb2="0.4 0.45 0.35" markrgb="0.6 0.6 0.6" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="20 20"/>
  </asset>

  <worldbody>
    <light pos="0 0 20" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" pos="0 0 -0.25" material="groundplane"
      contype="0" conaffinity="0"/>
  </worldbody>

  <custom>
    <text name="wheelrail:track" data="rail=UIC60 inclination=1:40 gauge=1.435 layout='straight L=20; transition L=15 R=30; curve L=60 R=30'"/>
    <text name="wheelrail:drive" data="body=middle_carbody mode=forward speed=5"/>
  </custom>
  <keyframe>
    <!-- home: the design pose (qpos0), wheels on their rails -->
    <key name="home" qpos="0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
