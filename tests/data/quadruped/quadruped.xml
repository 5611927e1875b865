<!-- A small quadruped for the MuJoCo export tests (written for them): a torso on a free
     joint, four two-hinge legs, a mesh nose (asset path relative to meshdir), a rear site
     "tail_mount" with x up and z pointing backwards, and a standing keyframe. -->
<mujoco model="quadruped">
  <compiler angle="degree" meshdir="meshes"/>
  <option timestep="0.0005" integrator="implicitfast"/>
  <asset>
    <mesh name="nose" file="nose.obj"/>
  </asset>
  <default>
    <joint damping="0.5" armature="0.01"/>
    <geom rgba="0.6 0.6 0.55 1" friction="1 0.005 0.0001"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="3 3 0.1" rgba="0.8 0.8 0.8 1"/>
    <body name="torso" pos="0 0 0.45">
      <freejoint name="root"/>
      <geom name="torso" type="box" size="0.3 0.12 0.06" mass="8"/>
      <geom name="nose" type="mesh" mesh="nose" pos="0.3 0 0" mass="0.1"/>
      <site name="imu" pos="0 0 0.06"/>
      <site name="tail_mount" pos="-0.3 0 0.02" xyaxes="0 0 1 0 1 0"/>
      <body name="fl_thigh" pos="0.25 0.15 0">
        <joint name="fl_hip" axis="0 1 0" range="-60 60"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.025" mass="0.6"/>
        <body name="fl_shin" pos="0 0 -0.2">
          <joint name="fl_knee" axis="0 1 0" range="-120 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.02" mass="0.3"/>
        </body>
      </body>
      <body name="fr_thigh" pos="0.25 -0.15 0">
        <joint name="fr_hip" axis="0 1 0" range="-60 60"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.025" mass="0.6"/>
        <body name="fr_shin" pos="0 0 -0.2">
          <joint name="fr_knee" axis="0 1 0" range="-120 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.02" mass="0.3"/>
        </body>
      </body>
      <body name="hl_thigh" pos="-0.25 0.15 0">
        <joint name="hl_hip" axis="0 1 0" range="-60 60"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.025" mass="0.6"/>
        <body name="hl_shin" pos="0 0 -0.2">
          <joint name="hl_knee" axis="0 1 0" range="-120 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.02" mass="0.3"/>
        </body>
      </body>
      <body name="hr_thigh" pos="-0.25 -0.15 0">
        <joint name="hr_hip" axis="0 1 0" range="-60 60"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.025" mass="0.6"/>
        <body name="hr_shin" pos="0 0 -0.2">
          <joint name="hr_knee" axis="0 1 0" range="-120 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.02" mass="0.3"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="fl_hip" joint="fl_hip" kp="60"/>
    <position name="fl_knee" joint="fl_knee" kp="60"/>
    <position name="fr_hip" joint="fr_hip" kp="60"/>
    <position name="fr_knee" joint="fr_knee" kp="60"/>
    <position name="hl_hip" joint="hl_hip" kp="60"/>
    <position name="hl_knee" joint="hl_knee" kp="60"/>
    <position name="hr_hip" joint="hr_hip" kp="60"/>
    <position name="hr_knee" joint="hr_knee" kp="60"/>
  </actuator>
  <keyframe>
    <key name="stand" qpos="0 0 0.38 1 0 0 0  0.5 -1 0.5 -1 0.5 -1 0.5 -1" ctrl="0.5 -1 0.5 -1 0.5 -1 0.5 -1"/>
  </keyframe>
</mujoco>
