<mujoco model="tramway2000">
  <!--
    Tramway 2000 (Samin & Fisette 2007, §1.4.4, fig. 1.15): three articulated carbodies, a BAS 2000
    bogie under each end carbody (mounted in opposite directions) and a conventional B4x4 bogie
    under the central carbody. The bogies are sub-systems of this one MJCF: their files are
    attached (MuJoCo <attach>) under the carbodies, the six bogie joints becoming the secondary
    suspension between carbody and bogie.
    Vehicle frame: x forward, y left, z up; the origin is the centre of the central carbody at the
    height of the articulations (1.0 m above the top of rail).
    Joints: 6 (central carbody) + 1 (front articulation: yaw) + 2 (rear articulation: yaw, pitch)
    + 2 x 24 (BAS 2000) + 12 (B4x4) = 69; closures 2 x 8 = 16; contacts 12; DOF 69 - 16 - 12 = 41.
    Lengths: 8.5 + 5.8 + 8.5 = 22.8 m; masses: 9.5 + 7.0 + 9.5 t carbodies, 2 x 2.13 t BAS 2000,
    3.0 t B4x4: 33.3 t (tare 33.7 t). README.md lists the sources.
  -->
  <asset>
    <model name="bas2000" file="../bas2000/bas2000.xml"/>
    <model name="b4x4" file="../b4x4/b4x4.xml"/>
  </asset>
  <!-- The vehicle itself (shared with scene.xml). -->
  <include file="tramway2000_body.xml"/>
</mujoco>
