<mujoco model="gaitcore_humanoid scene">
  <!-- The robot alone on a flat floor (the same world as gaitcore.sim.humanoid.robot.add_floor).
       The training field, gantry and rope are built by gaitcore.sim.platform.scene. -->
  <include file="robot.xml"/>
  <worldbody>
    <light name="sun" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" rgba="0.8 0.8 0.78 1" friction="1.0 0.005 0.0001"/>
  </worldbody>
</mujoco>
