<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="osclab" tests="6" failures="0" errors="0" time="T">
  <testsuite name="02_computed_torque" tests="6" failures="0" errors="0" time="T">
    <properties>
      <property name="title" value="Lab 02: joint computed torque on the two-link arm"/>
      <property name="submission" value="<work>/lab02_class/class/reference.lua"/>
      <property name="score" value="10"/>
      <property name="max_score" value="10"/>
    </properties>
    <testcase name="exact model: each joint follows its closed form" classname="02_computed_torque.set_point" time="T">
      <properties>
        <property name="number" value="1.1"/>
        <property name="points" value="3"/>
        <property name="max_points" value="3"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="exact model: closed form from another pose with other gains" classname="02_computed_torque.set_point" time="T">
      <properties>
        <property name="number" value="1.2"/>
        <property name="points" value="1"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="hidden"/>
      </properties>
    </testcase>
    <testcase name="exact model: tracks a fast quintic move" classname="02_computed_torque.tracking" time="T">
      <properties>
        <property name="number" value="2.1"/>
        <property name="points" value="2"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="exact model: tracks a move elsewhere" classname="02_computed_torque.tracking" time="T">
      <properties>
        <property name="number" value="2.2"/>
        <property name="points" value="1"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="hidden"/>
      </properties>
    </testcase>
    <testcase name="wrong model: steady-state error Kp^-1 M_hat^-1 (g - g_hat)" classname="02_computed_torque.model_mismatch" time="T">
      <properties>
        <property name="number" value="3.1"/>
        <property name="points" value="2"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="wrong model elsewhere: steady-state error as predicted" classname="02_computed_torque.model_mismatch" time="T">
      <properties>
        <property name="number" value="3.2"/>
        <property name="points" value="1"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="hidden"/>
      </properties>
    </testcase>
  </testsuite>
</testsuites>
