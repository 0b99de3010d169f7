<mujoco model="open_toolbox">
  <!-- A 26 x 15 x 10 cm toolbox (3 kg, loose on the table) whose lid is hinged along its back edge and
       spring-loaded open (hinge spring towards 1.6 rad). Two spring-loaded bolts, one on each side, sit over
       lugs on the lid's front corners and hold it shut. A bolt must be pulled 2.5 cm outward to clear its
       lug; with only one bolt pulled, the other still holds the lid. Inertias are explicit: the robot's
       compiler settings derive inertia only from geom groups 4-5. -->
  <worldbody>
    <body name="toolbox" pos="0 0.53 0">
      <freejoint name="toolbox_joint"/>
      <inertial pos="0 0 0.05" mass="3.0" diaginertia="0.008 0.019 0.022"/>
      <geom name="toolbox" type="box" size="0.13 0.075 0.05" pos="0 0 0.05" rgba="0.75 0.12 0.1 1"
            friction="1 0.005 0.0001"/>
      <body name="latch_left" pos="-0.144 -0.055 0.138">
        <!-- spring-loaded bolt: pulled outward it releases the lid's lug; let go it snaps back -->
        <joint name="latch_left_slide" type="slide" axis="-1 0 0" range="0 0.045" stiffness="60" springref="0"
               damping="2"/>
        <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <geom name="latch_left" type="box" size="0.012 0.01 0.025" rgba="0.9 0.75 0.1 1" condim="4"
              friction="1.2 0.01 0.001"/>
      </body>
      <geom name="latch_left_bracket" type="box" size="0.004 0.012 0.022" pos="-0.134 -0.055 0.078"
            contype="0" conaffinity="0" rgba="0.25 0.25 0.28 1"/>
      <body name="latch_right" pos="0.144 -0.055 0.138">
        <!-- spring-loaded bolt: pulled outward it releases the lid's lug; let go it snaps back -->
        <joint name="latch_right_slide" type="slide" axis="1 0 0" range="0 0.045" stiffness="60" springref="0"
               damping="2"/>
        <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <geom name="latch_right" type="box" size="0.012 0.01 0.025" rgba="0.9 0.75 0.1 1" condim="4"
              friction="1.2 0.01 0.001"/>
      </body>
      <geom name="latch_right_bracket" type="box" size="0.004 0.012 0.022" pos="0.134 -0.055 0.078"
            contype="0" conaffinity="0" rgba="0.25 0.25 0.28 1"/>
      <body name="toolbox_lid" pos="0 0.075 0.1">
        <joint name="lid_hinge" type="hinge" axis="-1 0 0" range="0 1.6" stiffness="0.6" springref="1.6"
               damping="0.3"/>
        <inertial pos="0 -0.075 0.008" mass="0.4" diaginertia="0.0008 0.0023 0.003"/>
        <geom name="toolbox_lid" type="box" size="0.13 0.075 0.008" pos="0 -0.075 0.008" rgba="0.8 0.15 0.12 1"/>
        <geom name="toolbox_handle" type="box" size="0.06 0.008 0.006" pos="0 -0.075 0.022" contype="0"
              conaffinity="0" rgba="0.15 0.15 0.17 1"/>
        <geom name="lid_lug_left" type="box" size="0.01 0.008 0.004" pos="-0.140 -0.13 0.008"
              rgba="0.25 0.25 0.28 1"/>
        <geom name="lid_lug_right" type="box" size="0.01 0.008 0.004" pos="0.140 -0.13 0.008"
              rgba="0.25 0.25 0.28 1"/>
      </body>
    </body>
  </worldbody>
</mujoco>
