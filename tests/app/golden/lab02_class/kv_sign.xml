<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="osclab" tests="6" failures="6" errors="0" time="T">
  <testsuite name="02_computed_torque" tests="6" failures="6" errors="0" time="T">
    <properties>
      <property name="title" value="Lab 02: joint computed torque on the two-link arm"/>
      <property name="submission" value="<work>/lab02_class/class/kv_sign.lua"/>
      <property name="score" value="0"/>
      <property name="max_score" value="10"/>
    </properties>
    <testcase name="exact model: each joint follows its closed form" classname="02_computed_torque.set_point" time="T">
      <properties>
        <property name="number" value="1.1"/>
        <property name="points" value="0"/>
        <property name="max_points" value="3"/>
        <property name="visibility" value="visible"/>
      </properties>
      <failure message="Test Failed: with the exact model each joint&apos;s error should follow (e0 + wn e0 t) exp(-wn t) within 1 % of its step" type="check">Test Failed: with the exact model each joint&apos;s error should follow (e0 + wn e0 t) exp(-wn t) within 1 % of its step
the run diverged at t = 0.304 s: qd1 = 1000.5 rad/s exceeds 1000 at t = 0.304 s</failure>
    </testcase>
    <testcase name="exact model: closed form from another pose with other gains" classname="02_computed_torque.set_point" time="T">
      <properties>
        <property name="number" value="1.2"/>
        <property name="points" value="0"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="hidden"/>
      </properties>
      <failure message="Test Failed (a hidden check: what it expected and what it saw are for your instructor)" type="check">Test Failed (a hidden check: what it expected and what it saw are for your instructor)</failure>
    </testcase>
    <testcase name="exact model: tracks a fast quintic move" classname="02_computed_torque.tracking" time="T">
      <properties>
        <property name="number" value="2.1"/>
        <property name="points" value="0"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
      <failure message="Test Failed: with the exact model ||q_d - q|| should stay below 2 mrad during the move" type="check">Test Failed: with the exact model ||q_d - q|| should stay below 2 mrad during the move
the run diverged at t = 1.05 s: qd1 = -1001.3 rad/s exceeds 1000 at t = 1.05 s; max ||q_d - q|| [rad]: expected &lt;= 0.002, seen 91.15</failure>
    </testcase>
    <testcase name="exact model: tracks a move elsewhere" classname="02_computed_torque.tracking" time="T">
      <properties>
        <property name="number" value="2.2"/>
        <property name="points" value="0"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="hidden"/>
      </properties>
      <failure message="Test Failed (a hidden check: what it expected and what it saw are for your instructor)" type="check">Test Failed (a hidden check: what it expected and what it saw are for your instructor)</failure>
    </testcase>
    <testcase name="wrong model: steady-state error Kp^-1 M_hat^-1 (g - g_hat)" classname="02_computed_torque.model_mismatch" time="T">
      <properties>
        <property name="number" value="3.1"/>
        <property name="points" value="0"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
      <failure message="Test Failed: with the wrong model the arm should settle at the error predicted from the model&apos;s M and g" type="check">Test Failed: with the wrong model the arm should settle at the error predicted from the model&apos;s M and g
the run diverged at t = 0.852 s: qd1 = -1003.95 rad/s exceeds 1000 at t = 0.852 s</failure>
    </testcase>
    <testcase name="wrong model elsewhere: steady-state error as predicted" classname="02_computed_torque.model_mismatch" time="T">
      <properties>
        <property name="number" value="3.2"/>
        <property name="points" value="0"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="hidden"/>
      </properties>
      <failure message="Test Failed (a hidden check: what it expected and what it saw are for your instructor)" type="check">Test Failed (a hidden check: what it expected and what it saw are for your instructor)</failure>
    </testcase>
  </testsuite>
</testsuites>
