<mujoco model="tsai2000_upu">
  <compiler angle="radian" inertiafromgeom="false"/>

  <option timestep="0.001" gravity="0 0 -9.80665" integrator="implicitfast"/>

  <worldbody>
    <light name="sun" castshadow="false" pos="0 0 30" type="directional"/>
    <light name="fill" castshadow="false" pos="20 -20 5" dir="-0.696311 0.696311 -0.174078" diffuse="0.4 0.4 0.4" type="directional"/>
    <body name="base">
      <geom size="2.94393 0.053526" type="cylinder" contype="0" conaffinity="0" rgba="0.6 0.6 0.65 0.6" mass="0"/>
      <body name="platform" pos="-1.5 0 1">
        <inertial pos="0 0 0" mass="1.5" diaginertia="0.08 0.08 0.08"/>
        <joint name="platform_x" type="slide" ref="-1.5" axis="1 0 0"/>
        <joint name="platform_y" type="slide" axis="0 1 0"/>
        <joint name="platform_z" type="slide" ref="1"/>
        <joint name="platform_rot" type="ball"/>
        <geom size="0.810518 0.053526" type="cylinder" contype="0" conaffinity="0" rgba="0.2 0.4 0.8 1" mass="0"/>
      </body>
      <body name="cylinder1" pos="-2.12 1.374 0" quat="0.792436 0.472346 0.197595 0.331497">
        <inertial pos="0 0 0.5" mass="0.1" diaginertia="0.00625 0.00625 0.00625"/>
        <joint name="base_u1_a" axis="1 0 0"/>
        <joint name="base_u1_b" axis="0 1 0"/>
        <geom size="0.080289 0.346864" pos="0 0 0.346864" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.25 0.25 0.28 1" mass="0"/>
        <body name="piston1" pos="0 0 1.26133">
          <inertial pos="0 0 -0.5" mass="0.1" diaginertia="0.00625 0.00625 0.00625"/>
          <joint name="slide1" type="slide" ref="1.26133"/>
          <joint name="spin1"/>
          <geom size="0.0481734 0.378398" pos="0 0 -0.378398" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.8 0.8 0.85 1" mass="0"/>
          <body name="yoke1">
            <inertial pos="0 0 0" mass="1e-10" diaginertia="1e-10 1e-10 1e-10"/>
            <joint name="top_u1_a" axis="0 -1 0"/>
            <joint name="top_u1_b" axis="1 0 0"/>
            <geom size="0.104376" contype="0" conaffinity="0" rgba="0.9 0.5 0.1 1" mass="0"/>
          </body>
        </body>
      </body>
      <body name="cylinder2" pos="-2.38 1.224 0" quat="0.851965 0.507921 0.0651211 0.109231">
        <inertial pos="0 0 0.5" mass="0.1" diaginertia="0.00625 0.00625 0.00625"/>
        <joint name="base_u2_a" axis="1 0 0"/>
        <joint name="base_u2_b" axis="0 1 0"/>
        <geom size="0.080289 0.346966" pos="0 0 0.346966" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.25 0.25 0.28 1" mass="0"/>
        <body name="piston2" pos="0 0 1.2617">
          <inertial pos="0 0 -0.5" mass="0.1" diaginertia="0.00625 0.00625 0.00625"/>
          <joint name="slide2" type="slide" ref="1.2617"/>
          <joint name="spin2"/>
          <geom size="0.0481734 0.378509" pos="0 0 -0.378509" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.8 0.8 0.85 1" mass="0"/>
          <body name="yoke2">
            <inertial pos="0 0 0" mass="1e-10" diaginertia="1e-10 1e-10 1e-10"/>
            <joint name="top_u2_a" axis="0 -1 0"/>
            <joint name="top_u2_b" axis="1 0 0"/>
            <geom size="0.104376" contype="0" conaffinity="0" rgba="0.9 0.5 0.1 1" mass="0"/>
          </body>
        </body>
      </body>
      <body name="cylinder3" pos="-2.38 -1.224 0" quat="0.109231 0.0651211 0.507921 0.851965">
        <inertial pos="0 0 0.5" mass="0.1" diaginertia="0.00625 0.00625 0.00625"/>
        <joint name="base_u3_a" axis="1 0 0"/>
        <joint name="base_u3_b" axis="0 1 0"/>
        <geom size="0.080289 0.346966" pos="0 0 0.346966" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.25 0.25 0.28 1" mass="0"/>
        <body name="piston3" pos="0 0 1.2617">
          <inertial pos="0 0 -0.5" mass="0.1" diaginertia="0.00625 0.00625 0.00625"/>
          <joint name="slide3" type="slide" ref="1.2617"/>
          <joint name="spin3"/>
          <geom size="0.0481734 0.378509" pos="0 0 -0.378509" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.8 0.8 0.85 1" mass="0"/>
          <body name="yoke3">
            <inertial pos="0 0 0" mass="1e-10" diaginertia="1e-10 1e-10 1e-10"/>
            <joint name="top_u3_a" axis="0 -1 0"/>
            <joint name="top_u3_b" axis="1 0 0"/>
            <geom size="0.104376" contype="0" conaffinity="0" rgba="0.9 0.5 0.1 1" mass="0"/>
          </body>
        </body>
      </body>
      <body name="cylinder4" pos="-2.12 -1.374 0" quat="0.331497 0.197595 0.472346 0.792436">
        <inertial pos="0 0 0.5" mass="0.1" diaginertia="0.00625 0.00625 0.00625"/>
        <joint name="base_u4_a" axis="1 0 0"/>
        <joint name="base_u4_b" axis="0 1 0"/>
        <geom size="0.080289 0.346864" pos="0 0 0.346864" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.25 0.25 0.28 1" mass="0"/>
        <body name="piston4" pos="0 0 1.26133">
          <inertial pos="0 0 -0.5" mass="0.1" diaginertia="0.00625 0.00625 0.00625"/>
          <joint name="slide4" type="slide" ref="1.26133"/>
          <joint name="spin4"/>
          <geom size="0.0481734 0.378398" pos="0 0 -0.378398" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.8 0.8 0.85 1" mass="0"/>
          <body name="yoke4">
            <inertial pos="0 0 0" mass="1e-10" diaginertia="1e-10 1e-10 1e-10"/>
            <joint name="top_u4_a" axis="0 -1 0"/>
            <joint name="top_u4_b" axis="1 0 0"/>
            <geom size="0.104376" contype="0" conaffinity="0" rgba="0.9 0.5 0.1 1" mass="0"/>
          </body>
        </body>
      </body>
      <body name="cylinder5" pos="0 -0.15 0" quat="0.683323 0.407385 -0.310268 -0.520424">
        <inertial pos="0 0 0.5" mass="0.1" diaginertia="0.00625 0.00625 0.00625"/>
        <joint name="base_u5_a" axis="1 0 0"/>
        <joint name="base_u5_b" axis="0 1 0"/>
        <geom size="0.080289 0.346972" pos="0 0 0.346972" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.25 0.25 0.28 1" mass="0"/>
        <body name="piston5" pos="0 0 1.26172">
          <inertial pos="0 0 -0.5" mass="0.1" diaginertia="0.00625 0.00625 0.00625"/>
          <joint name="slide5" type="slide" ref="1.26172"/>
          <joint name="spin5"/>
          <geom size="0.0481734 0.378515" pos="0 0 -0.378515" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.8 0.8 0.85 1" mass="0"/>
          <body name="yoke5">
            <inertial pos="0 0 0" mass="1e-10" diaginertia="1e-10 1e-10 1e-10"/>
            <joint name="top_u5_a" axis="0 -1 0"/>
            <joint name="top_u5_b" axis="1 0 0"/>
            <geom size="0.104376" contype="0" conaffinity="0" rgba="0.9 0.5 0.1 1" mass="0"/>
          </body>
        </body>
      </body>
      <body name="cylinder6" pos="0 0.15 0" quat="-0.520424 -0.310268 0.407385 0.683323">
        <inertial pos="0 0 0.5" mass="0.1" diaginertia="0.00625 0.00625 0.00625"/>
        <joint name="base_u6_a" axis="1 0 0"/>
        <joint name="base_u6_b" axis="0 1 0"/>
        <geom size="0.080289 0.346972" pos="0 0 0.346972" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.25 0.25 0.28 1" mass="0"/>
        <body name="piston6" pos="0 0 1.26172">
          <inertial pos="0 0 -0.5" mass="0.1" diaginertia="0.00625 0.00625 0.00625"/>
          <joint name="slide6" type="slide" ref="1.26172"/>
          <joint name="spin6"/>
          <geom size="0.0481734 0.378515" pos="0 0 -0.378515" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.8 0.8 0.85 1" mass="0"/>
          <body name="yoke6">
            <inertial pos="0 0 0" mass="1e-10" diaginertia="1e-10 1e-10 1e-10"/>
            <joint name="top_u6_a" axis="0 -1 0"/>
            <joint name="top_u6_b" axis="1 0 0"/>
            <geom size="0.104376" contype="0" conaffinity="0" rgba="0.9 0.5 0.1 1" mass="0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <weld name="closure1" body1="yoke1" body2="platform" anchor="0.17 0.595 -0.4" relpose="0 0 0 0.792436 -0.472346 -0.197595 -0.331497" solref="0.002" solimp="0.9999 0.9999"/>
    <weld name="closure2" body1="yoke2" body2="platform" anchor="-0.6 0.15 -0.4" relpose="0 0 0 0.851965 -0.507921 -0.0651211 -0.109231" solref="0.002" solimp="0.9999 0.9999"/>
    <weld name="closure3" body1="yoke3" body2="platform" anchor="-0.6 -0.15 -0.4" relpose="0 0 0 -0.109231 0.0651211 0.507921 0.851965" solref="0.002" solimp="0.9999 0.9999"/>
    <weld name="closure4" body1="yoke4" body2="platform" anchor="0.17 -0.595 -0.4" relpose="0 0 0 -0.331497 0.197595 0.472346 0.792436" solref="0.002" solimp="0.9999 0.9999"/>
    <weld name="closure5" body1="yoke5" body2="platform" anchor="0.43 -0.445 -0.4" relpose="0 0 0 0.683323 -0.407385 0.310268 0.520424" solref="0.002" solimp="0.9999 0.9999"/>
    <weld name="closure6" body1="yoke6" body2="platform" anchor="0.43 0.445 -0.4" relpose="0 0 0 0.520424 -0.310268 0.407385 0.683323" solref="0.002" solimp="0.9999 0.9999"/>
  </equality>

  <actuator>
    <general name="leg1" joint="slide1" ctrllimited="false" forcelimited="false"/>
    <general name="leg2" joint="slide2" ctrllimited="false" forcelimited="false"/>
    <general name="leg3" joint="slide3" ctrllimited="false" forcelimited="false"/>
    <general name="leg4" joint="slide4" ctrllimited="false" forcelimited="false"/>
    <general name="leg5" joint="slide5" ctrllimited="false" forcelimited="false"/>
    <general name="leg6" joint="slide6" ctrllimited="false" forcelimited="false"/>
  </actuator>
</mujoco>
