<mujoco model="nao scene">
  <include file="nao.xml"/>
  <visual>
    <quality offsamples="0" shadowsize="0" numslices="16" numstacks="10"/>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.6 0.6 0.6" specular="0 0 0"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0"/>
  </asset>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom name="floor" type="plane" size="5 5 0.05" material="grid" contype="2"
          conaffinity="3" friction="0.7 0.005 0.0001"/>
  </worldbody>
  <keyframe>
    <key name="home" qpos="0 0 0.3128107171 1 0 0 0 0 0.25 0 0 -0.45 0.9 -0.45 0 0 0 -0.45 0.9 -0.45 0 1.45 0.15 -1.2 -0.5 0 0.25 1.45 -0.15 1.2 0.5 0 0.25" ctrl="0 0.25 1.45 0.15 -1.2 -0.5 0 0 0 -0.45 0.9 -0.45 0 0 -0.45 0.9 -0.45 0 1.45 -0.15 1.2 0.5 0 0.25 0.25"/>
  </keyframe>
</mujoco>
