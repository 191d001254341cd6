<mujoco model="nsrt_upu">
  <compiler angle="radian" inertiafromgeom="false"/>

  <option timestep="0.001" gravity="0 0 -9.80665" integrator="implicitfast"/>

  <worldbody>
    <light name="sun" castshadow="false" pos="0 0 30" type="directional"/>
    <light name="fill" castshadow="false" pos="20 -20 5" dir="-0.696311 0.696311 -0.174078" diffuse="0.4 0.4 0.4" type="directional"/>
    <body name="azimuth">
      <inertial pos="0 0 0" mass="1e-10" diaginertia="1e-10 1e-10 1e-10"/>
      <joint name="azimuth"/>
      <body name="elevation">
        <inertial pos="0 0 0" mass="1e-10" diaginertia="1e-10 1e-10 1e-10"/>
        <joint name="elevation" axis="1 0 0"/>
        <geom size="0.0165 1.1" quat="0.707107 0 -0.707107 0" type="capsule" contype="0" conaffinity="0" rgba="0.3 0.6 0.3 0.4" mass="0"/>
        <body name="base" pos="0 11 0" quat="0.707107 0.707107 0 0">
          <geom size="1.21 0.022" type="cylinder" contype="0" conaffinity="0" rgba="0.6 0.6 0.65 0.6" mass="0"/>
          <body name="platform" pos="0 0 1">
            <inertial pos="0 0 0.25" quat="0.5 0.5 -0.5 0.5" mass="550" diaginertia="420 230 230"/>
            <joint name="platform_x" type="slide" axis="1 0 0"/>
            <joint name="platform_y" type="slide" axis="0 1 0"/>
            <joint name="platform_z" type="slide" ref="1"/>
            <joint name="platform_rot" type="ball"/>
            <geom size="0.825 0.022" type="cylinder" contype="0" conaffinity="0" rgba="0.2 0.4 0.8 1" mass="0"/>
          </body>
          <body name="cylinder1" pos="1.08329 -0.191013 0" quat="0.835147 0.267277 -0.146527 -0.457846">
            <inertial pos="0 0 0.32" mass="16" diaginertia="0.549855 0.549855 0.02"/>
            <joint name="base_u1_a" axis="1 0 0"/>
            <joint name="base_u1_b" axis="0 1 0"/>
            <geom size="0.033 0.337761" pos="0 0 0.337761" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.25 0.25 0.28 1" mass="0"/>
            <body name="piston1" pos="0 0 1.22822">
              <inertial pos="0 0 -0.4" mass="6" diaginertia="0.3 0.3 0.004"/>
              <joint name="slide1" type="slide" ref="1.22822"/>
              <joint name="spin1"/>
              <geom size="0.0198 0.368466" pos="0 0 -0.368466" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.8 0.8 0.85 1" mass="0"/>
              <body name="yoke1">
                <inertial pos="0 0 0" mass="1" diaginertia="0.001 0.001 0.001"/>
                <joint name="top_u1_a" axis="0 -1 0"/>
                <joint name="top_u1_b" axis="1 0 0"/>
                <geom size="0.0429" contype="0" conaffinity="0" rgba="0.9 0.5 0.1 1" mass="0"/>
              </body>
            </body>
            <body name="rotor1" pos="0 0 0.32">
              <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1e-10" diaginertia="4e-05 2e-05 2e-05"/>
              <joint name="rotor1"/>
            </body>
            <body name="screw1" pos="0 0 0.32">
              <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1e-10" diaginertia="0.00025 0.000125 0.000125"/>
              <joint name="screw1"/>
            </body>
          </body>
          <body name="cylinder2" pos="1.08329 0.191013 0" quat="-0.457846 -0.146527 0.267277 0.835147">
            <inertial pos="0 0 0.32" mass="16" diaginertia="0.549855 0.549855 0.02"/>
            <joint name="base_u2_a" axis="1 0 0"/>
            <joint name="base_u2_b" axis="0 1 0"/>
            <geom size="0.033 0.337761" pos="0 0 0.337761" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.25 0.25 0.28 1" mass="0"/>
            <body name="piston2" pos="0 0 1.22822">
              <inertial pos="0 0 -0.4" mass="6" diaginertia="0.3 0.3 0.004"/>
              <joint name="slide2" type="slide" ref="1.22822"/>
              <joint name="spin2"/>
              <geom size="0.0198 0.368466" pos="0 0 -0.368466" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.8 0.8 0.85 1" mass="0"/>
              <body name="yoke2">
                <inertial pos="0 0 0" mass="1" diaginertia="0.001 0.001 0.001"/>
                <joint name="top_u2_a" axis="0 -1 0"/>
                <joint name="top_u2_b" axis="1 0 0"/>
                <geom size="0.0429" contype="0" conaffinity="0" rgba="0.9 0.5 0.1 1" mass="0"/>
              </body>
            </body>
            <body name="rotor2" pos="0 0 0.32">
              <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1e-10" diaginertia="4e-05 2e-05 2e-05"/>
              <joint name="rotor2"/>
            </body>
            <body name="screw2" pos="0 0 0.32">
              <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1e-10" diaginertia="0.00025 0.000125 0.000125"/>
              <joint name="screw2"/>
            </body>
          </body>
          <body name="cylinder3" pos="-0.376222 1.03366 0" quat="0.81408 0.260535 0.158205 0.494335">
            <inertial pos="0 0 0.32" mass="16" diaginertia="0.549855 0.549855 0.02"/>
            <joint name="base_u3_a" axis="1 0 0"/>
            <joint name="base_u3_b" axis="0 1 0"/>
            <geom size="0.033 0.337761" pos="0 0 0.337761" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.25 0.25 0.28 1" mass="0"/>
            <body name="piston3" pos="0 0 1.22822">
              <inertial pos="0 0 -0.4" mass="6" diaginertia="0.3 0.3 0.004"/>
              <joint name="slide3" type="slide" ref="1.22822"/>
              <joint name="spin3"/>
              <geom size="0.0198 0.368466" pos="0 0 -0.368466" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.8 0.8 0.85 1" mass="0"/>
              <body name="yoke3">
                <inertial pos="0 0 0" mass="1" diaginertia="0.001 0.001 0.001"/>
                <joint name="top_u3_a" axis="0 -1 0"/>
                <joint name="top_u3_b" axis="1 0 0"/>
                <geom size="0.0429" contype="0" conaffinity="0" rgba="0.9 0.5 0.1 1" mass="0"/>
              </body>
            </body>
            <body name="rotor3" pos="0 0 0.32">
              <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1e-10" diaginertia="4e-05 2e-05 2e-05"/>
              <joint name="rotor3"/>
            </body>
            <body name="screw3" pos="0 0 0.32">
              <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1e-10" diaginertia="0.00025 0.000125 0.000125"/>
              <joint name="screw3"/>
            </body>
          </body>
          <body name="cylinder4" pos="-0.707066 0.842649 0" quat="0.952181 0.304732 -0.00674214 -0.0210668">
            <inertial pos="0 0 0.32" mass="16" diaginertia="0.549855 0.549855 0.02"/>
            <joint name="base_u4_a" axis="1 0 0"/>
            <joint name="base_u4_b" axis="0 1 0"/>
            <geom size="0.033 0.337761" pos="0 0 0.337761" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.25 0.25 0.28 1" mass="0"/>
            <body name="piston4" pos="0 0 1.22822">
              <inertial pos="0 0 -0.4" mass="6" diaginertia="0.3 0.3 0.004"/>
              <joint name="slide4" type="slide" ref="1.22822"/>
              <joint name="spin4"/>
              <geom size="0.0198 0.368466" pos="0 0 -0.368466" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.8 0.8 0.85 1" mass="0"/>
              <body name="yoke4">
                <inertial pos="0 0 0" mass="1" diaginertia="0.001 0.001 0.001"/>
                <joint name="top_u4_a" axis="0 -1 0"/>
                <joint name="top_u4_b" axis="1 0 0"/>
                <geom size="0.0429" contype="0" conaffinity="0" rgba="0.9 0.5 0.1 1" mass="0"/>
              </body>
            </body>
            <body name="rotor4" pos="0 0 0.32">
              <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1e-10" diaginertia="4e-05 2e-05 2e-05"/>
              <joint name="rotor4"/>
            </body>
            <body name="screw4" pos="0 0 0.32">
              <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1e-10" diaginertia="0.00025 0.000125 0.000125"/>
              <joint name="screw4"/>
            </body>
          </body>
          <body name="cylinder5" pos="-0.707066 -0.842649 0" quat="-0.0210668 -0.00674214 0.304732 0.952181">
            <inertial pos="0 0 0.32" mass="16" diaginertia="0.549855 0.549855 0.02"/>
            <joint name="base_u5_a" axis="1 0 0"/>
            <joint name="base_u5_b" axis="0 1 0"/>
            <geom size="0.033 0.337761" pos="0 0 0.337761" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.25 0.25 0.28 1" mass="0"/>
            <body name="piston5" pos="0 0 1.22822">
              <inertial pos="0 0 -0.4" mass="6" diaginertia="0.3 0.3 0.004"/>
              <joint name="slide5" type="slide" ref="1.22822"/>
              <joint name="spin5"/>
              <geom size="0.0198 0.368466" pos="0 0 -0.368466" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.8 0.8 0.85 1" mass="0"/>
              <body name="yoke5">
                <inertial pos="0 0 0" mass="1" diaginertia="0.001 0.001 0.001"/>
                <joint name="top_u5_a" axis="0 -1 0"/>
                <joint name="top_u5_b" axis="1 0 0"/>
                <geom size="0.0429" contype="0" conaffinity="0" rgba="0.9 0.5 0.1 1" mass="0"/>
              </body>
            </body>
            <body name="rotor5" pos="0 0 0.32">
              <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1e-10" diaginertia="4e-05 2e-05 2e-05"/>
              <joint name="rotor5"/>
            </body>
            <body name="screw5" pos="0 0 0.32">
              <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1e-10" diaginertia="0.00025 0.000125 0.000125"/>
              <joint name="screw5"/>
            </body>
          </body>
          <body name="cylinder6" pos="-0.376222 -1.03366 0" quat="0.494335 0.158205 0.260535 0.81408">
            <inertial pos="0 0 0.32" mass="16" diaginertia="0.549855 0.549855 0.02"/>
            <joint name="base_u6_a" axis="1 0 0"/>
            <joint name="base_u6_b" axis="0 1 0"/>
            <geom size="0.033 0.337761" pos="0 0 0.337761" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.25 0.25 0.28 1" mass="0"/>
            <body name="piston6" pos="0 0 1.22822">
              <inertial pos="0 0 -0.4" mass="6" diaginertia="0.3 0.3 0.004"/>
              <joint name="slide6" type="slide" ref="1.22822"/>
              <joint name="spin6"/>
              <geom size="0.0198 0.368466" pos="0 0 -0.368466" quat="0 1 0 0" type="capsule" contype="0" conaffinity="0" rgba="0.8 0.8 0.85 1" mass="0"/>
              <body name="yoke6">
                <inertial pos="0 0 0" mass="1" diaginertia="0.001 0.001 0.001"/>
                <joint name="top_u6_a" axis="0 -1 0"/>
                <joint name="top_u6_b" axis="1 0 0"/>
                <geom size="0.0429" contype="0" conaffinity="0" rgba="0.9 0.5 0.1 1" mass="0"/>
              </body>
            </body>
            <body name="rotor6" pos="0 0 0.32">
              <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1e-10" diaginertia="4e-05 2e-05 2e-05"/>
              <joint name="rotor6"/>
            </body>
            <body name="screw6" pos="0 0 0.32">
              <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1e-10" diaginertia="0.00025 0.000125 0.000125"/>
              <joint name="screw6"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <fixed name="screw_relation1" springlength="0">
      <joint joint="slide1" coef="1"/>
      <joint joint="screw1" coef="-0.000795775"/>
      <joint joint="spin1" coef="0.000795775"/>
    </fixed>
    <fixed name="screw_relation2" springlength="0">
      <joint joint="slide2" coef="1"/>
      <joint joint="screw2" coef="-0.000795775"/>
      <joint joint="spin2" coef="0.000795775"/>
    </fixed>
    <fixed name="screw_relation3" springlength="0">
      <joint joint="slide3" coef="1"/>
      <joint joint="screw3" coef="-0.000795775"/>
      <joint joint="spin3" coef="0.000795775"/>
    </fixed>
    <fixed name="screw_relation4" springlength="0">
      <joint joint="slide4" coef="1"/>
      <joint joint="screw4" coef="-0.000795775"/>
      <joint joint="spin4" coef="0.000795775"/>
    </fixed>
    <fixed name="screw_relation5" springlength="0">
      <joint joint="slide5" coef="1"/>
      <joint joint="screw5" coef="-0.000795775"/>
      <joint joint="spin5" coef="0.000795775"/>
    </fixed>
    <fixed name="screw_relation6" springlength="0">
      <joint joint="slide6" coef="1"/>
      <joint joint="screw6" coef="-0.000795775"/>
      <joint joint="spin6" coef="0.000795775"/>
    </fixed>
  </tendon>

  <equality>
    <weld name="closure1" body1="yoke1" body2="platform" anchor="0.482091 -0.574533 0" relpose="0 0 0 0.835147 -0.267277 0.146527 0.457846" solref="0.002" solimp="0.9999 0.9999"/>
    <weld name="closure2" body1="yoke2" body2="platform" anchor="0.482091 0.574533 0" relpose="0 0 0 0.457846 -0.146527 0.267277 0.835147" solref="0.002" solimp="0.9999 0.9999"/>
    <weld name="closure3" body1="yoke3" body2="platform" anchor="0.256515 0.704769 0" relpose="0 0 0 0.81408 -0.260535 -0.158205 -0.494335" solref="0.002" solimp="0.9999 0.9999"/>
    <weld name="closure4" body1="yoke4" body2="platform" anchor="-0.738606 0.130236 0" relpose="0 0 0 0.952181 -0.304732 0.00674214 0.0210668" solref="0.002" solimp="0.9999 0.9999"/>
    <weld name="closure5" body1="yoke5" body2="platform" anchor="-0.738606 -0.130236 0" relpose="0 0 0 0.0210668 -0.00674214 0.304732 0.952181" solref="0.002" solimp="0.9999 0.9999"/>
    <weld name="closure6" body1="yoke6" body2="platform" anchor="0.256515 -0.704769 0" relpose="0 0 0 -0.494335 0.158205 0.260535 0.81408" solref="0.002" solimp="0.9999 0.9999"/>
    <joint name="gear1" joint1="rotor1" joint2="screw1" polycoef="0 10 0 0 0" solref="0.002" solimp="0.9999 0.9999"/>

    <tendon name="nut1" tendon1="screw_relation1" polycoef="0 0 0 0 0" solref="0.002" solimp="0.9999 0.9999"/>
    <joint name="gear2" joint1="rotor2" joint2="screw2" polycoef="0 10 0 0 0" solref="0.002" solimp="0.9999 0.9999"/>

    <tendon name="nut2" tendon1="screw_relation2" polycoef="0 0 0 0 0" solref="0.002" solimp="0.9999 0.9999"/>
    <joint name="gear3" joint1="rotor3" joint2="screw3" polycoef="0 10 0 0 0" solref="0.002" solimp="0.9999 0.9999"/>

    <tendon name="nut3" tendon1="screw_relation3" polycoef="0 0 0 0 0" solref="0.002" solimp="0.9999 0.9999"/>
    <joint name="gear4" joint1="rotor4" joint2="screw4" polycoef="0 10 0 0 0" solref="0.002" solimp="0.9999 0.9999"/>

    <tendon name="nut4" tendon1="screw_relation4" polycoef="0 0 0 0 0" solref="0.002" solimp="0.9999 0.9999"/>
    <joint name="gear5" joint1="rotor5" joint2="screw5" polycoef="0 10 0 0 0" solref="0.002" solimp="0.9999 0.9999"/>

    <tendon name="nut5" tendon1="screw_relation5" polycoef="0 0 0 0 0" solref="0.002" solimp="0.9999 0.9999"/>
    <joint name="gear6" joint1="rotor6" joint2="screw6" polycoef="0 10 0 0 0" solref="0.002" solimp="0.9999 0.9999"/>

    <tendon name="nut6" tendon1="screw_relation6" polycoef="0 0 0 0 0" solref="0.002" solimp="0.9999 0.9999"/>
  </equality>

  <actuator>
    <general name="leg1" joint="rotor1" ctrllimited="false" forcelimited="false"/>
    <general name="leg2" joint="rotor2" ctrllimited="false" forcelimited="false"/>
    <general name="leg3" joint="rotor3" ctrllimited="false" forcelimited="false"/>
    <general name="leg4" joint="rotor4" ctrllimited="false" forcelimited="false"/>
    <general name="leg5" joint="rotor5" ctrllimited="false" forcelimited="false"/>
    <general name="leg6" joint="rotor6" ctrllimited="false" forcelimited="false"/>
    <general name="elevation_drive" joint="elevation" ctrllimited="false" forcelimited="false"/>
    <general name="azimuth_drive" joint="azimuth" ctrllimited="false" forcelimited="false"/>
  </actuator>
</mujoco>
