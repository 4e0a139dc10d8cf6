<mujoco model="diffdrive">
  <!-- A tall differential-drive base in the shape of Habitat's agent cylinder (radius 0.18 m), with a head
       camera at a human-like height. The body origin sits on the floor between the wheels. -->
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="diffdrive">
      <default class="visual">
        <geom contype="0" conaffinity="0" group="1" density="0"/>
      </default>
      <!-- Collides with walls and furniture (contype 2 in the house), never with the floor. -->
      <default class="collision">
        <geom contype="0" conaffinity="2" group="4" friction="0.3 0.005 0.0001" rgba="0.2 0.6 0.9 0.4"/>
      </default>
      <!-- Wheels touch the floor (contype 1) and nothing else. -->
      <default class="wheel">
        <geom type="cylinder" size="0.05 0.012" contype="0" conaffinity="1" group="4" condim="3"
              friction="1.5 0.01 0.0001" mass="0.3" rgba="0.1 0.1 0.1 1"/>
        <!-- Armature damps spring-back after turns (0.01 measured on this stack; 0.003 accelerates 2x faster and the
             closed loop corrects the rest). -->
        <joint type="hinge" axis="0 1 0" armature="0.003" damping="0.002"/>
        <!-- Velocity servo on each wheel; forcerange keeps the base from climbing walls (0.6 measured on this stack). -->
        <velocity kv="0.5" forcerange="-0.8 0.8"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="shell" rgba="0.86 0.87 0.9 1" specular="0.3" shininess="0.4"/>
    <material name="trim" rgba="0.15 0.16 0.18 1" specular="0.2"/>
    <material name="accent" rgba="0.1 0.45 0.85 1" specular="0.4"/>
    <material name="lens" rgba="0.02 0.02 0.03 1" specular="0.8" shininess="0.9"/>
    <material name="tyre" rgba="0.08 0.08 0.08 1"/>
  </asset>

  <worldbody>
    <!-- sleep="never": the house enables MuJoCo's sleeping for its static geoms, and the robot must be
         simulated in every substep (an actuated tree never sleeps anyway; this says it outright). -->
    <body name="base" childclass="diffdrive" sleep="never">
      <!-- A wheeled base on a flat floor: it slides in x, y, z and turns about z, but cannot roll or pitch.
           With a free joint, bumping a chair back at 0.7 m tipped the 1 m body back 5 degrees (the push
           times its height beats the weight times the caster lever), and caster impacts made it hop. -->
      <joint name="root_x" type="slide" axis="1 0 0" damping="0" armature="0"/>
      <joint name="root_y" type="slide" axis="0 1 0" damping="0" armature="0"/>
      <joint name="root_z" type="slide" axis="0 0 1" damping="0" armature="0"/>
      <joint name="root_yaw" type="hinge" axis="0 0 1" damping="0" armature="0"/>
      <inertial pos="0 0 0.06" mass="6" diaginertia="0.12 0.12 0.08"/>
      <!-- One collision cylinder over the whole height band the occupancy grid covers (0.02-1.0 m), so the
           disc footprint is exactly what can touch an obstacle. -->
      <geom name="body_collision" class="collision" type="cylinder" size="0.18 0.475" pos="0 0 0.525"/>
      <geom name="chassis" class="visual" type="cylinder" size="0.18 0.09" pos="0 0 0.15" material="shell"/>
      <geom name="bumper_trim" class="visual" type="cylinder" size="0.181 0.02" pos="0 0 0.08" material="trim"/>
      <geom name="deck" class="visual" type="cylinder" size="0.17 0.01" pos="0 0 0.245" material="accent"/>
      <geom name="column" class="visual" type="cylinder" size="0.06 0.3" pos="-0.02 0 0.55" material="trim"/>
      <geom name="tray" class="visual" type="cylinder" size="0.15 0.012" pos="0 0 0.6" material="shell"/>
      <geom name="head" class="visual" type="box" size="0.08 0.11 0.06" pos="0.04 0 0.9" material="shell"/>
      <geom name="visor" class="visual" type="box" size="0.005 0.09 0.03" pos="0.12 0 0.9" material="lens"/>
      <site name="hand" pos="0 0 0.62" size="0.02" rgba="1 1 1 0" group="5"/>
      <!-- Slightly wider than the collision cylinder: the touch sensor over it reports bumps into obstacles. -->
      <site name="bumper" type="cylinder" size="0.185 0.475" pos="0 0 0.525" rgba="1 0 0 0" group="5"/>
      <camera name="head_camera" pos="0.13 0 0.9" xyaxes="0 -1 0 0 0 1" fovy="90"/>

      <body name="left_wheel" pos="0 0.13 0.05">
        <joint name="left_wheel" class="wheel"/>
        <geom name="left_tyre" class="wheel" euler="1.5707963 0 0" material="tyre"/>
      </body>
      <body name="right_wheel" pos="0 -0.13 0.05">
        <joint name="right_wheel" class="wheel"/>
        <geom name="right_tyre" class="wheel" euler="1.5707963 0 0" material="tyre"/>
      </body>
      <!-- Casters are for looks: the base cannot pitch, so the driven wheels carry all the weight. -->
      <geom name="front_caster" class="visual" type="sphere" size="0.02" pos="0.13 0 0.02" material="trim"/>
      <geom name="rear_caster" class="visual" type="sphere" size="0.02" pos="-0.13 0 0.02" material="trim"/>
    </body>
  </worldbody>

  <actuator>
    <velocity name="left_wheel" class="wheel" joint="left_wheel"/>
    <velocity name="right_wheel" class="wheel" joint="right_wheel"/>
  </actuator>

  <sensor>
    <touch name="bumper" site="bumper"/>
  </sensor>
</mujoco>
