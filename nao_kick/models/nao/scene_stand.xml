<mujoco model="nao test stand">
  <include file="nao.xml"/>
  <visual>
    <quality offsamples="0" shadowsize="0" numslices="16" numstacks="10"/>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.6 0.6 0.6" specular="0 0 0"/>
  </visual>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom name="floor" type="plane" size="2 2 0.05" contype="2" conaffinity="3"/>
  </worldbody>
  <equality>
    <weld name="stand" body1="torso" relpose="0 0 -0.5 1 0 0 0"/>
  </equality>
  <keyframe>
    <key name="home" qpos="0 0 0.5 1 0 0 0 0 0.25 0 0 -0.45 0.9 -0.45 0 0 0 -0.45 0.9 -0.45 0 1.45 0.15 -1.2 -0.5 0 0.25 1.45 -0.15 1.2 0.5 0 0.25" ctrl="0 0.25 1.45 0.15 -1.2 -0.5 0 0 0 -0.45 0.9 -0.45 0 0 -0.45 0.9 -0.45 0 1.45 -0.15 1.2 0.5 0 0.25 0.25"/>
  </keyframe>
</mujoco>
