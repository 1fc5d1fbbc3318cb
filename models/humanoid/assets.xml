<!-- Materials of the umf humanoid; "{prefix}" becomes the humanoid's name prefix. -->
<material name="{prefix}skin" rgba="0.80 0.62 0.50 1"/>
<material name="{prefix}torso" rgba="0.25 0.45 0.75 1"/>
<material name="{prefix}legs" rgba="0.20 0.25 0.35 1"/>
<material name="{prefix}feet" rgba="0.15 0.15 0.15 1"/>
<material name="{prefix}site" rgba="1.0 0.2 0.2 0.6"/>
