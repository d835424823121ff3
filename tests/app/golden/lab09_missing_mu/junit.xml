<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="osclab" tests="16" failures="8" errors="0" time="T">
  <testsuite name="09_spatial_osc" tests="16" failures="8" errors="0" time="T">
    <properties>
      <property name="title" value="Lab 09: spatial operational space control (UR5e pose task, SO(3) errors, singularities)"/>
      <property name="submission" value="tests/labs/wrong/09_spatial_osc/missing_mu.lua"/>
      <property name="score" value="11"/>
      <property name="max_score" value="22"/>
    </properties>
    <testcase name="exp_map is Rodrigues&apos; formula" classname="09_spatial_osc.rotations" time="T">
      <properties>
        <property name="number" value="1.1"/>
        <property name="points" value="1"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="log_map inverts exp_map" classname="09_spatial_osc.rotations" time="T">
      <properties>
        <property name="number" value="1.2"/>
        <property name="points" value="2"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="log_map near angle 0" classname="09_spatial_osc.rotations" time="T">
      <properties>
        <property name="number" value="1.3"/>
        <property name="points" value="1"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="log_map near angle pi" classname="09_spatial_osc.rotations" time="T">
      <properties>
        <property name="number" value="1.4"/>
        <property name="points" value="2"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="orientation_error is log(R_d R^T)" classname="09_spatial_osc.rotations" time="T">
      <properties>
        <property name="number" value="1.5"/>
        <property name="points" value="2"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="the maps at other rotations (hidden)" classname="09_spatial_osc.rotations" time="T">
      <properties>
        <property name="number" value="1.6"/>
        <property name="points" value="1"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="hidden"/>
      </properties>
    </testcase>
    <testcase name="position step: the closed form" classname="09_spatial_osc.position_step" time="T">
      <properties>
        <property name="number" value="2.1"/>
        <property name="points" value="0"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
      <failure message="Test Failed: with a perfect model the position error should follow e0 (1 + wn t) exp(-wn t) and the orientation stay put" type="check">Test Failed: with a perfect model the position error should follow e0 (1 + wn t) exp(-wn t) and the orientation stay put
largest |e_o| / |e0| [rad/m]: expected &lt;= 0.01, seen 0.0142</failure>
    </testcase>
    <testcase name="position step elsewhere with other gains (hidden)" classname="09_spatial_osc.position_step" time="T">
      <properties>
        <property name="number" value="2.2"/>
        <property name="points" value="0"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="hidden"/>
      </properties>
      <failure message="Test Failed (a hidden check: what it expected and what it saw are for your instructor)" type="check">Test Failed (a hidden check: what it expected and what it saw are for your instructor)</failure>
    </testcase>
    <testcase name="rotation about a fixed axis: the closed form" classname="09_spatial_osc.rotation_step" time="T">
      <properties>
        <property name="number" value="3.1"/>
        <property name="points" value="0"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
      <failure message="Test Failed: from rest the flange turns about the error&apos;s own axis and log(R_d R^T) follows e0 (1 + wn t) exp(-wn t)" type="check">Test Failed: from rest the flange turns about the error&apos;s own axis and log(R_d R^T) follows e0 (1 + wn t) exp(-wn t)
largest |e_o - closed form| / angle: expected &lt;= 0.01, seen 0.01103</failure>
    </testcase>
    <testcase name="spinning across the axis: first order in the angle" classname="09_spatial_osc.rotation_step" time="T">
      <properties>
        <property name="number" value="3.2"/>
        <property name="points" value="1"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="rotation steps with other gains (hidden)" classname="09_spatial_osc.rotation_step" time="T">
      <properties>
        <property name="number" value="3.3"/>
        <property name="points" value="0"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="hidden"/>
      </properties>
      <failure message="Test Failed (a hidden check: what it expected and what it saw are for your instructor)" type="check">Test Failed (a hidden check: what it expected and what it saw are for your instructor)</failure>
    </testcase>
    <testcase name="a pose path is tracked" classname="09_spatial_osc.tracking" time="T">
      <properties>
        <property name="number" value="4.1"/>
        <property name="points" value="0"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
      <failure message="Test Failed: along a line with a slerp the pose error should stay below 1e-3 (m and rad)" type="check">Test Failed: along a line with a slerp the pose error should stay below 1e-3 (m and rad)
largest |x_d - x|: expected &lt;= 0.001, seen 0.009952</failure>
    </testcase>
    <testcase name="the same law as the engine&apos;s" classname="09_spatial_osc.tracking" time="T">
      <properties>
        <property name="number" value="4.2"/>
        <property name="points" value="0"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="visible"/>
      </properties>
      <failure message="Test Failed: your run should match osclab.cartesian_computed_torque&apos;s (F = Lambda F* + mu + p) on the same path" type="check">Test Failed: your run should match osclab.cartesian_computed_torque&apos;s (F = Lambda F* + mu + p) on the same path
largest difference of the pose paths: expected &lt;= 1e-07, seen 0.01103</failure>
    </testcase>
    <testcase name="another path with other gains (hidden)" classname="09_spatial_osc.tracking" time="T">
      <properties>
        <property name="number" value="4.3"/>
        <property name="points" value="0"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="hidden"/>
      </properties>
      <failure message="Test Failed (a hidden check: what it expected and what it saw are for your instructor)" type="check">Test Failed (a hidden check: what it expected and what it saw are for your instructor)</failure>
    </testcase>
    <testcase name="near gimbal lock the rotation vector works" classname="09_spatial_osc.euler" time="T">
      <properties>
        <property name="number" value="5.1"/>
        <property name="points" value="0"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="visible"/>
      </properties>
      <failure message="Test Failed: towards pitch pi/2 - 0.05 your law&apos;s error should follow the closed form and reach the target" type="check">Test Failed: towards pitch pi/2 - 0.05 your law&apos;s error should follow the closed form and reach the target
largest |e_o - closed form| / |e0|: expected &lt;= 0.01, seen 0.04702</failure>
    </testcase>
    <testcase name="across yaw = pi it turns the short way" classname="09_spatial_osc.euler" time="T">
      <properties>
        <property name="number" value="5.2"/>
        <property name="points" value="1"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
  </testsuite>
</testsuites>
