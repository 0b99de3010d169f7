<mujoco model="insertion">
  <!-- ACT's insertion objects: a red peg (12 x 2 x 2 cm) and a blue socket (12 cm tube, 3.6 cm bore)
       with a red pin inside its centre; the peg is inserted when it touches the pin. -->
  <default>
    <default class="insertion">
      <geom condim="4" friction="1.5 0.02 0.0005" solref="0.005 1" solimp="0.95 0.99 0.001"/>
    </default>
  </default>
  <worldbody>
    <body name="peg" pos="0.15 0.5 0.01" childclass="insertion">
      <joint name="peg_joint" type="free" damping="0.0005"/>
      <inertial pos="0 0 0" mass="0.05" diaginertia="6e-5 6e-5 6e-5"/>
      <geom name="red_peg" type="box" size="0.06 0.01 0.01" rgba="0.9 0.1 0.1 1"/>
    </body>
    <body name="socket" pos="-0.15 0.5 0.022" childclass="insertion">
      <joint name="socket_joint" type="free" damping="0.0005"/>
      <inertial pos="0 0 0" mass="0.05" diaginertia="6e-5 6e-5 6e-5"/>
      <geom name="socket-1" type="box" pos="0 0 -0.02" size="0.06 0.018 0.002" rgba="0.1 0.2 0.9 1"/>
      <geom name="socket-2" type="box" pos="0 0 0.02" size="0.06 0.018 0.002" rgba="0.1 0.2 0.9 1"/>
      <geom name="socket-3" type="box" pos="0 0.02 0" size="0.06 0.002 0.022" rgba="0.1 0.2 0.9 1"/>
      <geom name="socket-4" type="box" pos="0 -0.02 0" size="0.06 0.002 0.022" rgba="0.1 0.2 0.9 1"/>
      <geom name="pin" type="box" pos="0 0 0" size="0.04 0.01 0.01" rgba="0.9 0.1 0.1 1"/>
    </body>
  </worldbody>
</mujoco>
