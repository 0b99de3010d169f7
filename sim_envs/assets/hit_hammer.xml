<mujoco model="hit_hammer">
  <!-- A hammer (18 cm handle, 240 g in all) lying on the table, and a wooden block with a nail that a hit
       drives in: the nail sits on a slide joint whose dry friction (frictionloss) holds it until the hammer
       head pushes it down. The hammer rests level on its head and an end cap, with the handle 1.4 cm clear of
       the table so the fingers can close around it. Inertias are explicit: the robot's compiler settings
       derive inertia only from geom groups 4-5. -->
  <worldbody>
    <body name="hammer" pos="0.17 0.5 0.025">
      <freejoint name="hammer_joint"/>
      <inertial pos="-0.06 0 0" mass="0.24" diaginertia="0.0001 0.0008 0.0008"/>
      <geom name="hammer_handle" type="box" size="0.09 0.011 0.011" rgba="0.6 0.42 0.25 1"
            condim="4" friction="1.2 0.01 0.001"/>
      <geom name="hammer_cap" type="box" size="0.008 0.013 0.025" pos="0.082 0 0" rgba="0.2 0.2 0.22 1"/>
      <geom name="hammer_head" type="box" size="0.022 0.035 0.025" pos="-0.112 0 0" rgba="0.35 0.36 0.4 1"
            condim="4" friction="1 0.01 0.001"/>
    </body>
    <body name="nail_block" pos="-0.18 0.5 0.025">
      <freejoint name="nail_block_joint"/>
      <inertial pos="0 0 0" mass="0.3" diaginertia="1.3e-4 4.2e-4 4.2e-4"/>
      <geom name="nail_block" type="box" size="0.06 0.025 0.025" rgba="0.75 0.6 0.4 1"
            condim="4" friction="1.2 0.01 0.001"/>
      <body name="nail" pos="0.03 0 0.025" gravcomp="1">
        <joint name="nail_depth" type="slide" axis="0 0 1" range="-0.03 0" frictionloss="4" damping="2" solreffriction="0.004 1"/>
        <inertial pos="0 0 0.02" mass="0.01" diaginertia="1e-6 1e-6 1e-7"/>
        <geom name="nail" type="cylinder" size="0.004 0.02" pos="0 0 0.015" rgba="0.8 0.8 0.82 1"
              contype="0" conaffinity="0"/>
        <geom name="nail_head" type="cylinder" size="0.01 0.002" pos="0 0 0.035" rgba="0.8 0.8 0.82 1"/>
      </body>
    </body>
  </worldbody>
</mujoco>
