<mujoco model="handover_can">
  <!-- A soda-can sized cylinder (d = 4.8 cm, h = 12 cm, 120 g) and a flat target disc. The target has two
       slide joints so that reset can place it per seed; it has no contacts and feels no forces. -->
  <worldbody>
    <body name="can" pos="0.12 0.5 0.06">
      <freejoint name="can_joint"/>
      <!-- explicit inertia: the robot's compiler settings only derive inertia from geom groups 4-5 -->
      <inertial pos="0 0 0" mass="0.12" diaginertia="1.61e-4 1.61e-4 3.5e-5"/>
      <geom name="can" type="cylinder" size="0.024 0.06" rgba="0.85 0.18 0.14 1"
            condim="4" friction="1.2 0.01 0.001" solref="0.01 1" solimp="0.95 0.99 0.001"/>
      <geom name="can_label" type="cylinder" size="0.0245 0.025" pos="0 0 0.005"
            contype="0" conaffinity="0" rgba="0.95 0.95 0.95 1"/>
    </body>
    <body name="can_target" pos="0 0 0">
      <inertial pos="0 0 0" mass="0.01" diaginertia="1e-5 1e-5 1e-5"/>
      <joint name="can_target_x" type="slide" axis="1 0 0" damping="100"/>
      <joint name="can_target_y" type="slide" axis="0 1 0" damping="100"/>
      <geom name="can_target" type="cylinder" size="0.045 0.0008" pos="0 0 0.0008"
            contype="0" conaffinity="0" rgba="0.15 0.7 0.25 1"/>
    </body>
  </worldbody>
</mujoco>
