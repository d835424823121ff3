<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="osclab" tests="7" failures="0" errors="0" time="T">
  <testsuite name="mini_lab" tests="7" failures="0" errors="0" time="T">
    <properties>
      <property name="title" value="Mini lab: the grader&apos;s test fixture"/>
      <property name="submission" value="<work>/mini_class/class/reference.lua"/>
      <property name="score" value="10"/>
      <property name="max_score" value="10"/>
    </properties>
    <testcase name="adds" classname="mini_lab.arith" time="T">
      <properties>
        <property name="number" value="1.1"/>
        <property name="points" value="2"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="adds twice" classname="mini_lab.arith" time="T">
      <properties>
        <property name="number" value="1.2"/>
        <property name="points" value="1"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="adds other numbers" classname="mini_lab.arith" time="T">
      <properties>
        <property name="number" value="1.3"/>
        <property name="points" value="1"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="hidden"/>
      </properties>
    </testcase>
    <testcase name="scales like the reference" classname="mini_lab.vector" time="T">
      <properties>
        <property name="number" value="2.1"/>
        <property name="points" value="2"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="scales by another factor" classname="mini_lab.vector" time="T">
      <properties>
        <property name="number" value="2.2"/>
        <property name="points" value="1"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="after_due_date"/>
      </properties>
    </testcase>
    <testcase name="settles" classname="mini_lab.control" time="T">
      <properties>
        <property name="number" value="3.1"/>
        <property name="points" value="2"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
    <testcase name="settles fast (partial credit)" classname="mini_lab.control" time="T">
      <properties>
        <property name="number" value="3.2"/>
        <property name="points" value="1"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="visible"/>
      </properties>
    </testcase>
  </testsuite>
</testsuites>
