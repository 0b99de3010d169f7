<mujoco model="lift_board">
  <!-- A 50 x 6 x 2 cm, 1.2 kg board resting across two loose wooden blocks, so its ends overhang and the
       fingers can close around them without touching the table. Lifted at one end, the board pivots in
       the grasp about the far block: a one-armed grasp cannot hold a 1.2 kg board level. Inertias are
       explicit because the robot's compiler settings derive inertia only from geom groups 4-5. -->
  <worldbody>
    <body name="board" pos="0 0.5 0.05">
      <freejoint name="board_joint"/>
      <inertial pos="0 0 0" mass="1.2" diaginertia="0.0004 0.0250 0.0254"/>
      <geom name="board" type="box" size="0.25 0.03 0.01" rgba="0.72 0.52 0.3 1"
            condim="4" friction="1.0 0.01 0.001" solref="0.01 1" solimp="0.95 0.99 0.001"/>
    </body>
    <body name="block_left" pos="-0.12 0.5 0.02">
      <freejoint name="block_left_joint"/>
      <inertial pos="0 0 0" mass="0.3" diaginertia="2.4e-4 1.3e-4 2.9e-4"/>
      <geom name="block_left" type="box" size="0.03 0.045 0.02" rgba="0.3 0.35 0.6 1" friction="1 0.005 0.0001"/>
    </body>
    <body name="block_right" pos="0.12 0.5 0.02">
      <freejoint name="block_right_joint"/>
      <inertial pos="0 0 0" mass="0.3" diaginertia="2.4e-4 1.3e-4 2.9e-4"/>
      <geom name="block_right" type="box" size="0.03 0.045 0.02" rgba="0.3 0.35 0.6 1" friction="1 0.005 0.0001"/>
    </body>
  </worldbody>
</mujoco>
