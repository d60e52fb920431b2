<mujoco model="gaitcore_humanoid">
  <compiler angle="radian" autolimits="true" />
  <option timestep="0.002" integrator="implicitfast" />
  <default>
    <default class="robot">
      <geom contype="2" conaffinity="1" condim="3" friction="0.9 0.005 0.0001" group="1" rgba="0.85 0.85 0.82 1" />
      <default class="left_leg">
        <geom contype="4" conaffinity="9" />
      </default>
      <default class="right_leg">
        <geom contype="8" conaffinity="5" />
      </default>
      <site group="4" size="0.008" rgba="1 0.3 0.1 1" />
      <default class="mx64">
        <joint damping="0.909457" armature="0.012" frictionloss="0.05" />
        <position kp="45" forcerange="-6 6" />
      </default>
      <default class="mx28">
        <joint damping="0.434059" armature="0.005" frictionloss="0.03" />
        <position kp="12" forcerange="-2.5 2.5" />
      </default>
      <default class="play">
        <joint damping="0.002" armature="0.0001" frictionloss="0" solreflimit="0.005 1" />
      </default>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" rgba="0.1 0.1 0.1 1" />
      </default>
      <default class="marker">
        <geom contype="0" conaffinity="0" group="2" rgba="0.05 0.2 0.95 1" />
      </default>
    </default>
  </default>
  <worldbody>
    <body name="torso" childclass="robot" pos="0 0 0.25">
      <freejoint name="root" />
      <geom name="pelvis" type="box" size="0.045 0.065 0.035" pos="0 0 0.04" mass="0.9" rgba="0.25 0.27 0.30 1" />
      <site name="imu" pos="0 0 0.035" />
      <body name="left_hip_yaw_link" pos="0 0.035 0">
        <joint name="left_hip_yaw" class="mx64" pos="0 0 0" axis="0 0 1" range="-0.8 0.8" />
        <geom class="visual" type="box" size="0.012 0.016 0.012" pos="0 0 0.018" mass="0.1" />
        <body name="left_hip_roll_link">
          <joint name="left_hip_roll" class="mx64" pos="0 0 0" axis="1 0 0" range="-0.6 0.6" />
          <geom class="visual" type="box" size="0.02 0.012 0.012" mass="0.1" />
          <body name="left_thigh">
            <joint name="left_hip_pitch" class="mx64" pos="0 0 0" axis="0 -1 0" range="-1.2 1.8" />
            <geom name="left_thigh" class="left_leg" type="capsule" size="0.02" fromto="0 0 -0.02 0 0 -0.09" mass="0.35" />
            <body name="left_calf" pos="0 0 -0.11">
              <joint name="left_knee" class="mx64" pos="0 0 0" axis="0 1 0" range="-0.05 2.6" />
              <geom name="left_calf" class="left_leg" type="capsule" size="0.018" fromto="0 0 -0.01 0 0 -0.09" mass="0.25" />
              <body name="left_ankle_link" pos="0 0 -0.11">
                <joint name="left_ankle_pitch" class="mx64" pos="0 0 0" axis="0 -1 0" range="-1.2 1.2" />
                <geom class="visual" type="box" size="0.014 0.02 0.012" mass="0.1" />
                <body name="left_foot">
                  <joint name="left_ankle_roll" class="mx64" pos="0 0 0" axis="-1 0 0" range="-0.6 0.6" />
                  <site name="left_ankle" />
                  <geom name="left_sole" class="left_leg" type="box" rgba="0.2 0.2 0.2 1" size="0.065 0.04 0.005" pos="0 0.006 -0.025" mass="0.2" friction="1.0 0.005 0.0001" />
                  <geom class="visual" type="box" size="0.02 0.02 0.01" pos="0 0 -0.01" mass="0.0" />
                  <site name="left_sole" pos="0 0.006 -0.03" />
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="right_hip_yaw_link" pos="0 -0.035 0">
        <joint name="right_hip_yaw" class="mx64" pos="0 0 0" axis="0 0 1" range="-0.8 0.8" />
        <geom class="visual" type="box" size="0.012 0.016 0.012" pos="0 0 0.018" mass="0.1" />
        <body name="right_hip_roll_link">
          <joint name="right_hip_roll" class="mx64" pos="0 0 0" axis="1 0 0" range="-0.6 0.6" />
          <geom class="visual" type="box" size="0.02 0.012 0.012" mass="0.1" />
          <body name="right_thigh">
            <joint name="right_hip_pitch" class="mx64" pos="0 0 0" axis="0 -1 0" range="-1.2 1.8" />
            <geom name="right_thigh" class="right_leg" type="capsule" size="0.02" fromto="0 0 -0.02 0 0 -0.09" mass="0.35" />
            <body name="right_calf" pos="0 0 -0.11">
              <joint name="right_knee" class="mx64" pos="0 0 0" axis="0 1 0" range="-0.05 2.6" />
              <geom name="right_calf" class="right_leg" type="capsule" size="0.018" fromto="0 0 -0.01 0 0 -0.09" mass="0.25" />
              <body name="right_ankle_link" pos="0 0 -0.11">
                <joint name="right_ankle_pitch" class="mx64" pos="0 0 0" axis="0 -1 0" range="-1.2 1.2" />
                <geom class="visual" type="box" size="0.014 0.02 0.012" mass="0.1" />
                <body name="right_foot">
                  <joint name="right_ankle_roll" class="mx64" pos="0 0 0" axis="-1 0 0" range="-0.6 0.6" />
                  <site name="right_ankle" />
                  <geom name="right_sole" class="right_leg" type="box" rgba="0.2 0.2 0.2 1" size="0.065 0.04 0.005" pos="0 -0.006 -0.025" mass="0.2" friction="1.0 0.005 0.0001" />
                  <geom class="visual" type="box" size="0.02 0.02 0.01" pos="0 0 -0.01" mass="0.0" />
                  <site name="right_sole" pos="0 -0.006 -0.03" />
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="chest" pos="0 0 0.08">
        <joint name="waist_yaw" class="mx28" pos="0 0 0" axis="0 0 1" range="-1.2 1.2" />
        <geom name="chest" type="box" size="0.045 0.07 0.06" pos="0 0 0.07" mass="1.0" rgba="0.25 0.27 0.30 1" />
        <body name="left_shoulder_link" pos="0 0.085 0.11">
          <joint name="left_shoulder_pitch" class="mx28" pos="0 0 0" axis="0 1 0" range="-3 3" />
          <geom class="visual" type="box" size="0.012 0.012 0.012" mass="0.05" />
          <body name="left_arm_roll_link">
            <joint name="left_shoulder_roll" class="mx28" pos="0 0 0" axis="1 0 0" range="-0.3 2.8" />
            <geom class="visual" type="sphere" size="0.012" mass="0.03" />
            <body name="left_upper_arm">
              <joint name="left_upper_arm_yaw" class="mx28" pos="0 0 0" axis="0 0 1" range="-1.6 1.6" />
              <geom name="left_upper_arm" type="capsule" size="0.015" fromto="0 0 -0.015 0 0 -0.08" mass="0.12" />
              <body name="left_forearm" pos="0 0 -0.09">
                <joint name="left_elbow" class="mx28" pos="0 0 0" axis="0 1 0" range="-2.4 0.1" />
                <geom name="left_forearm" type="capsule" size="0.014" fromto="0 0 -0.01 0 0 -0.09" mass="0.1" />
              </body>
            </body>
          </body>
        </body>
        <body name="right_shoulder_link" pos="0 -0.085 0.11">
          <joint name="right_shoulder_pitch" class="mx28" pos="0 0 0" axis="0 1 0" range="-3 3" />
          <geom class="visual" type="box" size="0.012 0.012 0.012" mass="0.05" />
          <body name="right_arm_roll_link">
            <joint name="right_shoulder_roll" class="mx28" pos="0 0 0" axis="1 0 0" range="-2.8 0.3" />
            <geom class="visual" type="sphere" size="0.012" mass="0.03" />
            <body name="right_upper_arm">
              <joint name="right_upper_arm_yaw" class="mx28" pos="0 0 0" axis="0 0 1" range="-1.6 1.6" />
              <geom name="right_upper_arm" type="capsule" size="0.015" fromto="0 0 -0.015 0 0 -0.08" mass="0.12" />
              <body name="right_forearm" pos="0 0 -0.09">
                <joint name="right_elbow" class="mx28" pos="0 0 0" axis="0 1 0" range="-2.4 0.1" />
                <geom name="right_forearm" type="capsule" size="0.014" fromto="0 0 -0.01 0 0 -0.09" mass="0.1" />
              </body>
            </body>
          </body>
        </body>
        <body name="neck" pos="0 0 0.13">
          <joint name="head_yaw" class="mx28" pos="0 0 0" axis="0 0 1" range="-1.6 1.6" />
          <geom class="visual" type="cylinder" size="0.012 0.01" mass="0.05" />
          <body name="head" pos="0 0 0.015">
            <joint name="head_pitch" class="mx28" pos="0 0 0" axis="0 1 0" range="-0.8 1.2" />
            <geom name="head" type="sphere" size="0.04" pos="0 0 0.04" mass="0.25" rgba="0.25 0.27 0.30 1" />
            <geom name="head_marker" class="marker" type="sphere" size="0.012" pos="0 0 0.086" mass="0.0" />
            <site name="head_marker" pos="0 0 0.086" />
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>
    <exclude body1="left_foot" body2="right_foot" />
  </contact>
  <actuator>
    <position name="head_yaw" joint="head_yaw" class="mx28" ctrlrange="-3.1416 3.14006" />
    <position name="head_pitch" joint="head_pitch" class="mx28" ctrlrange="-3.1416 3.14006" />
    <position name="left_shoulder_pitch" joint="left_shoulder_pitch" class="mx28" ctrlrange="-3.1416 3.14006" />
    <position name="left_shoulder_roll" joint="left_shoulder_roll" class="mx28" ctrlrange="-3.1416 3.14006" />
    <position name="left_upper_arm_yaw" joint="left_upper_arm_yaw" class="mx28" ctrlrange="-3.1416 3.14006" />
    <position name="left_elbow" joint="left_elbow" class="mx28" ctrlrange="-3.1416 3.14006" />
    <position name="right_shoulder_pitch" joint="right_shoulder_pitch" class="mx28" ctrlrange="-3.1416 3.14006" />
    <position name="right_shoulder_roll" joint="right_shoulder_roll" class="mx28" ctrlrange="-3.1416 3.14006" />
    <position name="right_upper_arm_yaw" joint="right_upper_arm_yaw" class="mx28" ctrlrange="-3.1416 3.14006" />
    <position name="right_elbow" joint="right_elbow" class="mx28" ctrlrange="-3.1416 3.14006" />
    <position name="waist_yaw" joint="waist_yaw" class="mx28" ctrlrange="-3.1416 3.14006" />
    <position name="left_hip_yaw" joint="left_hip_yaw" class="mx64" ctrlrange="-3.1416 3.14006" />
    <position name="left_hip_roll" joint="left_hip_roll" class="mx64" ctrlrange="-3.1416 3.14006" />
    <position name="left_hip_pitch" joint="left_hip_pitch" class="mx64" ctrlrange="-3.1416 3.14006" />
    <position name="left_knee" joint="left_knee" class="mx64" ctrlrange="-3.1416 3.14006" />
    <position name="left_ankle_pitch" joint="left_ankle_pitch" class="mx64" ctrlrange="-3.1416 3.14006" />
    <position name="left_ankle_roll" joint="left_ankle_roll" class="mx64" ctrlrange="-3.1416 3.14006" />
    <position name="right_hip_yaw" joint="right_hip_yaw" class="mx64" ctrlrange="-3.14006 3.1416" />
    <position name="right_hip_roll" joint="right_hip_roll" class="mx64" ctrlrange="-3.14006 3.1416" />
    <position name="right_hip_pitch" joint="right_hip_pitch" class="mx64" ctrlrange="-3.1416 3.14006" />
    <position name="right_knee" joint="right_knee" class="mx64" ctrlrange="-3.1416 3.14006" />
    <position name="right_ankle_pitch" joint="right_ankle_pitch" class="mx64" ctrlrange="-3.1416 3.14006" />
    <position name="right_ankle_roll" joint="right_ankle_roll" class="mx64" ctrlrange="-3.14006 3.1416" />
  </actuator>
  <sensor>
    <framequat name="imu_quat" objtype="site" objname="imu" />
    <gyro name="imu_gyro" site="imu" />
    <accelerometer name="imu_acc" site="imu" />
    <framepos name="head_marker_pos" objtype="site" objname="head_marker" />
  </sensor>
  <keyframe>
    <key name="home" qpos="0 0 0.22 1 0 0 0 0 0 0.528357 1.05671 0.528357 0 0 0 0.528357 1.05671 0.528357 0 0 0 0 0 0 0 0 0 0 0 0" ctrl="0 0 0 0 0 0 0 0 0 0 0 0 0 0.528357 1.05671 0.528357 0 0 0 0.528357 1.05671 0.528357 0" />
  </keyframe>
</mujoco>
