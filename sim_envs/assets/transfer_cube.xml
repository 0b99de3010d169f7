<mujoco model="transfer_cube">
  <!-- ACT's red cube: 4 cm, 50 g, free. Contact tuned for a firm pinch grasp on mujoco 3.8. -->
  <worldbody>
    <body name="box" pos="0.1 0.5 0.02">
      <joint name="box_joint" type="free" damping="0.0005"/>
      <inertial pos="0 0 0" mass="0.05" diaginertia="2e-5 2e-5 2e-5"/>
      <geom name="red_box" type="box" size="0.02 0.02 0.02" rgba="0.9 0.1 0.1 1" condim="4"
            friction="1.5 0.02 0.0005" solref="0.005 1" solimp="0.95 0.99 0.001"/>
    </body>
  </worldbody>
</mujoco>
