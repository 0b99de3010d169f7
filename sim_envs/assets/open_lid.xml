<mujoco model="open_lid">
  <!-- A 20 cm pot (3 kg, loose on the table) whose lid (18 cm, 0.6 kg) sits inside a raised rim. The lid's two
       handles are on hinges about the tangent (world y at zero yaw), like swinging pot-lid ears: a gripper can
       lift a handle but cannot twist the lid through it. Lifted by one handle, the lid pivots about its far
       edge on the pot rim and hangs tilted; only both handles raised together bring it up level.
       Inertias are explicit: the robot's compiler settings derive inertia only from geom groups 4-5. -->
  <worldbody>
    <body name="pot" pos="0 0.52 0">
      <freejoint name="pot_joint"/>
      <inertial pos="0 0 0.04" mass="3.0" diaginertia="0.009 0.009 0.015"/>
      <geom name="pot" type="cylinder" size="0.1 0.04" pos="0 0 0.04" rgba="0.55 0.57 0.6 1" friction="1 0.005 0.0001"/>
      <geom name="pot_rim_0" type="box" size="0.004 0.021 0.008" pos="0.09900 0.00000 0.088" euler="0 0 0.00000" rgba="0.55 0.57 0.6 1"/>
      <geom name="pot_rim_1" type="box" size="0.004 0.021 0.008" pos="0.09146 0.03789 0.088" euler="0 0 0.39270" rgba="0.55 0.57 0.6 1"/>
      <geom name="pot_rim_2" type="box" size="0.004 0.021 0.008" pos="0.07000 0.07000 0.088" euler="0 0 0.78540" rgba="0.55 0.57 0.6 1"/>
      <geom name="pot_rim_3" type="box" size="0.004 0.021 0.008" pos="0.03789 0.09146 0.088" euler="0 0 1.17810" rgba="0.55 0.57 0.6 1"/>
      <geom name="pot_rim_4" type="box" size="0.004 0.021 0.008" pos="0.00000 0.09900 0.088" euler="0 0 1.57080" rgba="0.55 0.57 0.6 1"/>
      <geom name="pot_rim_5" type="box" size="0.004 0.021 0.008" pos="-0.03789 0.09146 0.088" euler="0 0 1.96350" rgba="0.55 0.57 0.6 1"/>
      <geom name="pot_rim_6" type="box" size="0.004 0.021 0.008" pos="-0.07000 0.07000 0.088" euler="0 0 2.35619" rgba="0.55 0.57 0.6 1"/>
      <geom name="pot_rim_7" type="box" size="0.004 0.021 0.008" pos="-0.09146 0.03789 0.088" euler="0 0 2.74889" rgba="0.55 0.57 0.6 1"/>
      <geom name="pot_rim_8" type="box" size="0.004 0.021 0.008" pos="-0.09900 0.00000 0.088" euler="0 0 3.14159" rgba="0.55 0.57 0.6 1"/>
      <geom name="pot_rim_9" type="box" size="0.004 0.021 0.008" pos="-0.09146 -0.03789 0.088" euler="0 0 3.53429" rgba="0.55 0.57 0.6 1"/>
      <geom name="pot_rim_10" type="box" size="0.004 0.021 0.008" pos="-0.07000 -0.07000 0.088" euler="0 0 3.92699" rgba="0.55 0.57 0.6 1"/>
      <geom name="pot_rim_11" type="box" size="0.004 0.021 0.008" pos="-0.03789 -0.09146 0.088" euler="0 0 4.31969" rgba="0.55 0.57 0.6 1"/>
      <geom name="pot_rim_12" type="box" size="0.004 0.021 0.008" pos="-0.00000 -0.09900 0.088" euler="0 0 4.71239" rgba="0.55 0.57 0.6 1"/>
      <geom name="pot_rim_13" type="box" size="0.004 0.021 0.008" pos="0.03789 -0.09146 0.088" euler="0 0 5.10509" rgba="0.55 0.57 0.6 1"/>
      <geom name="pot_rim_14" type="box" size="0.004 0.021 0.008" pos="0.07000 -0.07000 0.088" euler="0 0 5.49779" rgba="0.55 0.57 0.6 1"/>
      <geom name="pot_rim_15" type="box" size="0.004 0.021 0.008" pos="0.09146 -0.03789 0.088" euler="0 0 5.89049" rgba="0.55 0.57 0.6 1"/>
    </body>
    <body name="lid" pos="0 0.52 0.085">
      <freejoint name="lid_joint"/>
      <inertial pos="0 0 0" mass="0.6" diaginertia="0.0012 0.0012 0.0024"/>
      <geom name="lid" type="cylinder" size="0.09 0.005" rgba="0.7 0.72 0.75 1" condim="4" friction="1 0.01 0.001"/>
      <geom name="lid_knob_ring" type="cylinder" size="0.03 0.0015" pos="0 0 0.006" contype="0" conaffinity="0"
            rgba="0.5 0.5 0.52 1"/>
      <body name="lid_handle_left" pos="-0.055 0 0.005">
        <joint name="lid_handle_left_hinge" type="hinge" axis="0 1 0" range="-1.0 1.0" stiffness="0.05" damping="0.01"/>
        <inertial pos="0 0 0.025" mass="0.03" diaginertia="7e-6 1e-5 5e-6"/>
        <geom name="lid_handle_left" type="box" size="0.02 0.008 0.025" pos="0 0 0.025" rgba="0.15 0.15 0.17 1"
              condim="4" friction="1.2 0.01 0.001"/>
      </body>
      <body name="lid_handle_right" pos="0.055 0 0.005">
        <joint name="lid_handle_right_hinge" type="hinge" axis="0 1 0" range="-1.0 1.0" stiffness="0.05" damping="0.01"/>
        <inertial pos="0 0 0.025" mass="0.03" diaginertia="7e-6 1e-5 5e-6"/>
        <geom name="lid_handle_right" type="box" size="0.02 0.008 0.025" pos="0 0 0.025" rgba="0.15 0.15 0.17 1"
              condim="4" friction="1.2 0.01 0.001"/>
      </body>
    </body>
  </worldbody>
</mujoco>
