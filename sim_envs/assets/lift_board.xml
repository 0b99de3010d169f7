<mujoco model="lift_board">
  <!-- A 1.2 kg board, 50 cm long and 2 cm thick, resting across two loose blocks. Its middle is 10 cm wide,
       wider than the 7 cm gripper opening, so it can only be gripped by the 6 cm wide hand-hold tabs at its
       ends, which overhang the blocks so the fingers close around them without touching the table. Lifted at
       one end, the board pivots in the grasp about the far block: one grasp cannot hold it level.
       Inertias are explicit because the robot's compiler settings derive inertia only from geom groups 4-5. -->
  <worldbody>
    <body name="board" pos="0 0.5 0.05">
      <freejoint name="board_joint"/>
      <inertial pos="0 0 0" mass="1.2" diaginertia="0.0009 0.0230 0.0238"/>
      <geom name="board" type="box" size="0.17 0.05 0.01" rgba="0.72 0.52 0.3 1"
            condim="4" friction="1.0 0.01 0.001" solref="0.01 1" solimp="0.95 0.99 0.001"/>
      <geom name="board_tab_left" type="box" size="0.04 0.03 0.01" pos="-0.21 0 0" rgba="0.62 0.44 0.25 1"
            condim="4" friction="1.0 0.01 0.001" solref="0.01 1" solimp="0.95 0.99 0.001"/>
      <geom name="board_tab_right" type="box" size="0.04 0.03 0.01" pos="0.21 0 0" rgba="0.62 0.44 0.25 1"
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
