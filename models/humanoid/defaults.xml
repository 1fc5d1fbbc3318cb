<!-- Defaults of the umf humanoid (retarget/README.md). "{prefix}" becomes the humanoid's name
     prefix, so that several humanoids can share one model. Joint ranges, gains, damping,
     armature and densities are set per element from humanoid.json; only what every element
     shares is here. -->
<default class="{prefix}humanoid">
  <geom contype="1" conaffinity="1" condim="3" friction="1.0 0.005 0.0001" solref="0.02 1"
        solimp="0.9 0.95 0.001" material="{prefix}skin"/>
  <site type="sphere" size="0.012" group="4" material="{prefix}site"/>
  <joint stiffness="0" frictionloss="0"/>
  <position ctrllimited="true" forcelimited="true"/>
</default>
