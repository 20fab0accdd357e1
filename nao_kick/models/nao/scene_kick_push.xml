<mujoco model="nao kick scene with a projectile">
  <include file="nao.xml"/>
  <visual>
    <quality offsamples="0" shadowsize="0" numslices="16" numstacks="10"/>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.6 0.6 0.6" specular="0 0 0"/>
  </visual>
  <asset>
    <texture name="hall" type="skybox" builtin="gradient" rgb1="0.75 0.78 0.82" rgb2="0.45 0.47 0.5"
             width="64" height="64"/>
    <material name="carpet" rgba="0.18 0.5 0.2 1" reflectance="0" specular="0" shininess="0"/>
    <material name="line" rgba="0.95 0.95 0.95 1"/>
    <material name="goal" rgba="1 1 1 1"/>
    <texture name="ball" type="cube" builtin="checker" rgb1="0.97 0.97 0.97" rgb2="0.08 0.08 0.08"
             width="64" height="64"/>
    <material name="ball" texture="ball"/>
    <material name="projectile" rgba="0.2 0.3 0.9 1"/>
  </asset>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom name="floor" type="plane" size="5.2 3.7 0.05"
          material="carpet" contype="2" conaffinity="3" friction="0.7 0.005 0.0001"/>
    <geom type="box" pos="0 3 0.0005" size="4.525 0.025 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0 -3 0.0005" size="4.525 0.025 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="4.5 0 0.0005" size="0.025 3 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-4.5 0 0.0005" size="0.025 3 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0 0 0.0005" size="0.025 3 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="3.9 0 0.0005" size="0.025 1.1 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="4.2 1.1 0.0005" size="0.3 0.025 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="4.2 -1.1 0.0005" size="0.3 0.025 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="2.85 0 0.0005" size="0.025 2 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="3.675 2 0.0005" size="0.825 0.025 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="3.675 -2 0.0005" size="0.825 0.025 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="3.2 0 0.0005" size="0.05 0.025 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="3.2 0 0.0005" size="0.025 0.05 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-3.9 0 0.0005" size="0.025 1.1 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-4.2 1.1 0.0005" size="0.3 0.025 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-4.2 -1.1 0.0005" size="0.3 0.025 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-2.85 0 0.0005" size="0.025 2 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-3.675 2 0.0005" size="0.825 0.025 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-3.675 -2 0.0005" size="0.825 0.025 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-3.2 0 0.0005" size="0.05 0.025 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-3.2 0 0.0005" size="0.025 0.05 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0.746388545 0.07351285525 0.0005" euler="0 0 0.098175" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0.7177052518 0.2177135079 0.0005" euler="0 0 0.294524" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0.6614409483 0.3535475526 0.0005" euler="0 0 0.490874" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0.57975784 0.4757949631 0.0005" euler="0 0 0.687223" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0.4757949631 0.57975784 0.0005" euler="0 0 0.883573" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0.3535475526 0.6614409483 0.0005" euler="0 0 1.079922" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0.2177135079 0.7177052518 0.0005" euler="0 0 1.276272" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0.07351285525 0.746388545 0.0005" euler="0 0 1.472622" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-0.07351285525 0.746388545 0.0005" euler="0 0 1.668971" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-0.2177135079 0.7177052518 0.0005" euler="0 0 1.865321" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-0.3535475526 0.6614409483 0.0005" euler="0 0 2.061670" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-0.4757949631 0.57975784 0.0005" euler="0 0 2.258020" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-0.57975784 0.4757949631 0.0005" euler="0 0 2.454369" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-0.6614409483 0.3535475526 0.0005" euler="0 0 2.650719" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-0.7177052518 0.2177135079 0.0005" euler="0 0 2.847068" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-0.746388545 0.07351285525 0.0005" euler="0 0 3.043418" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-0.746388545 -0.07351285525 0.0005" euler="0 0 3.239767" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-0.7177052518 -0.2177135079 0.0005" euler="0 0 3.436117" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-0.6614409483 -0.3535475526 0.0005" euler="0 0 3.632467" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-0.57975784 -0.4757949631 0.0005" euler="0 0 3.828816" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-0.4757949631 -0.57975784 0.0005" euler="0 0 4.025166" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-0.3535475526 -0.6614409483 0.0005" euler="0 0 4.221515" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-0.2177135079 -0.7177052518 0.0005" euler="0 0 4.417865" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="-0.07351285525 -0.746388545 0.0005" euler="0 0 4.614214" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0.07351285525 -0.746388545 0.0005" euler="0 0 4.810564" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0.2177135079 -0.7177052518 0.0005" euler="0 0 5.006913" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0.3535475526 -0.6614409483 0.0005" euler="0 0 5.203263" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0.4757949631 -0.57975784 0.0005" euler="0 0 5.399612" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0.57975784 -0.4757949631 0.0005" euler="0 0 5.595962" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0.6614409483 -0.3535475526 0.0005" euler="0 0 5.792311" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0.7177052518 -0.2177135079 0.0005" euler="0 0 5.988661" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="box" pos="0.746388545 -0.07351285525 0.0005" euler="0 0 6.185011" size="0.025 0.07863107782 0.0005" material="line" contype="0" conaffinity="0"/>
    <geom type="cylinder" pos="4.55 0.8 0.4" size="0.05 0.4" material="goal" contype="2" conaffinity="3"/>
    <geom type="cylinder" pos="4.55 -0.8 0.4" size="0.05 0.4" material="goal" contype="2" conaffinity="3"/>
    <geom type="cylinder" fromto="4.55 0.8 0.8 4.55 -0.8 0.8" size="0.05" material="goal" contype="2" conaffinity="3"/>
    <geom type="box" pos="5 0 0.4" size="0.005 0.8 0.4" rgba="0.9 0.9 0.9 0.4" contype="2" conaffinity="3"/>
    <geom type="cylinder" pos="-4.55 0.8 0.4" size="0.05 0.4" material="goal" contype="2" conaffinity="3"/>
    <geom type="cylinder" pos="-4.55 -0.8 0.4" size="0.05 0.4" material="goal" contype="2" conaffinity="3"/>
    <geom type="cylinder" fromto="-4.55 0.8 0.8 -4.55 -0.8 0.8" size="0.05" material="goal" contype="2" conaffinity="3"/>
    <geom type="box" pos="-5 0 0.4" size="0.005 0.8 0.4" rgba="0.9 0.9 0.9 0.4" contype="2" conaffinity="3"/>
    <body name="ball" pos="-1.73 0.055 0.05">
      <freejoint name="ball"/>
      <geom name="ball" type="sphere" size="0.05" mass="0.044"
            material="ball" condim="6" priority="1" friction="0.7 0.005 0.0021"
            contype="2" conaffinity="3"
            solref="0.015 0.3"/>
    </body>
    <body name="projectile" pos="0 6 0.05">
      <freejoint name="projectile"/>
      <geom name="projectile" type="sphere" size="0.05" mass="0.044"
            material="projectile" condim="6" priority="1" friction="0.7 0.005 0.0021"
            contype="2" conaffinity="3"
            solref="0.015 0.3"/>
    </body>
  </worldbody>
  <sensor>
    <contact name="ball_robot_contact" body1="ball" subtree2="torso" data="found"/>
  </sensor>
  <keyframe>
    <key name="home" qpos="-2 0 0.3128107171 1 0 0 0 0 0.25 0 0 -0.45 0.9 -0.45 0 0 0 -0.45 0.9 -0.45 0 1.45 0.15 -1.2 -0.5 0 0.25 1.45 -0.15 1.2 0.5 0 0.25 -1.73 0.055 0.05 1 0 0 0 0 6 0.05 1 0 0 0" ctrl="0 0.25 1.45 0.15 -1.2 -0.5 0 0 0 -0.45 0.9 -0.45 0 0 -0.45 0.9 -0.45 0 1.45 -0.15 1.2 0.5 0 0.25 0.25"/>
  </keyframe>
</mujoco>
