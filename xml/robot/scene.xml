<mujoco model="diffdrive scene">
  <!-- The robot alone on a lit floor: for trying gains and looking at the model (`python -m mujoco.viewer`). -->
  <include file="diffdrive.xml"/>
  <statistic center="0 0 0.5" extent="2"/>
  <option timestep="0.01" integrator="implicitfast"/>
  <visual>
    <quality offsamples="0"/>
    <map znear="0.01" zfar="15"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6" specular="0 0 0"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.3 0.32 0.36" rgb2="0.22 0.24 0.27" width="256"
             height="256"/>
    <material name="grid" texture="grid" texrepeat="8 8" texuniform="true"/>
  </asset>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1" castshadow="false"/>
    <geom name="floor" type="plane" size="10 10 1" material="grid" contype="1" conaffinity="0"/>
    <geom name="wall" type="box" size="0.05 2 0.5" pos="2 0 0.5" contype="2" conaffinity="0" rgba="0.7 0.6 0.5 1"/>
  </worldbody>
</mujoco>
