<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="osclab" tests="10" failures="0" errors="0" time="T">
  <testsuite name="05_joint_space_ik" tests="10" failures="0" errors="0" time="T">
    <properties>
      <property name="title" value="Lab 05: the joint-based architecture (inverse kinematics + joint computed torque)"/>
      <property name="submission" value="solutions/05_joint_space_ik.lua"/>
      <property name="score" value="11"/>
      <property name="max_score" value="11"/>
    </properties>
    <testcase name="IK reaches the targets on both branches" classname="05_joint_space_ik.ik_round_trip" time="T">
      <properties>
        <property name="number" value="1.1"/>
        <property name="points" value="2"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="IK picks the branch asked for" classname="05_joint_space_ik.ik_round_trip" time="T">
      <properties>
        <property name="number" value="1.2"/>
        <property name="points" value="1"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="IK in all four quadrants (hidden)" classname="05_joint_space_ik.ik_round_trip" time="T">
      <properties>
        <property name="number" value="1.3"/>
        <property name="points" value="1"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="hidden"/>
      </properties>
    </testcase>
    <testcase name="joint_velocity solves J qd_d = xd_d" classname="05_joint_space_ik.rates" time="T">
      <properties>
        <property name="number" value="2.1"/>
        <property name="points" value="1"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="joint_acceleration solves J qdd_d + Jdot qd_d = xdd_d" classname="05_joint_space_ik.rates" time="T">
      <properties>
        <property name="number" value="2.2"/>
        <property name="points" value="2"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="rates at other states (hidden)" classname="05_joint_space_ik.rates" time="T">
      <properties>
        <property name="number" value="2.3"/>
        <property name="points" value="1"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="hidden"/>
      </properties>
    </testcase>
    <testcase name="the circle is tracked with the analytic qdd_d" classname="05_joint_space_ik.circle_analytic" time="T">
      <properties>
        <property name="number" value="3.1"/>
        <property name="points" value="2"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="elbow-down circle elsewhere (hidden)" classname="05_joint_space_ik.circle_elbow_down" time="T">
      <properties>
        <property name="number" value="9.1"/>
        <property name="points" value="1"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="hidden"/>
      </properties>
    </testcase>
    <testcase name="theory: one difference lags by T/2" classname="05_joint_space_ik.circle_one_difference" time="T">
      <properties>
        <property name="number" value="4.1"/>
        <property name="points" value="0"/>
        <property name="max_points" value="0"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="theory: two differences of q_d lag by T" classname="05_joint_space_ik.circle_positions" time="T">
      <properties>
        <property name="number" value="5.1"/>
        <property name="points" value="0"/>
        <property name="max_points" value="0"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
  </testsuite>
</testsuites>
