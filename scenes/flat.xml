<!-- umf flat arena (scenes/README.md): a ground plane at z = 0, Z-up, metres, radians.
     No humanoids: umf's scene builder (sim/) adds them, person i named "p<i>_...".
     Self-contained (builtin textures only) so that it compiles from memory. -->
<mujoco model="umf_flat">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <visual>
    <global offwidth="1280" offheight="720" azimuth="150" elevation="-20"/>
    <quality shadowsize="4096"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.4 0.4 0.4" specular="0.1 0.1 0.1"/>
  </visual>
  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.85"
             rgb2="0.1 0.15 0.2" width="256" height="256"/>
    <texture name="ground_grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4"
             rgb2="0.1 0.15 0.2" width="512" height="512" mark="edge" markrgb="0.6 0.6 0.6"/>
    <material name="ground" texture="ground_grid" texrepeat="20 20" reflectance="0.1"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 0 6" dir="0 0 -1" directional="true" diffuse="0.6 0.6 0.6"
           castshadow="true"/>
    <light name="fill" pos="-4 4 4" dir="1 -1 -1" diffuse="0.3 0.3 0.3" castshadow="false"/>
    <geom name="ground" type="plane" size="20 20 0.1" material="ground"/>
    <!-- fixed overview: 6 m in front (+X) and 3 m up, looking back at the origin -->
    <camera name="overview" mode="fixed" pos="6 0 3" xyaxes="0 1 0 -0.447 0 0.894" fovy="50"/>
    <!-- tracking: follows the centre of mass of everything (all persons) from the front left -->
    <camera name="track" mode="trackcom" pos="3.5 2.5 1.8" xyaxes="-0.581 0.814 0 -0.167 -0.119 0.979"
            fovy="50"/>
  </worldbody>
</mujoco>
