<?xml version="1.0" encoding="UTF-8"?>
<testsuites name="osclab" tests="7" failures="0" errors="7" time="T">
  <testsuite name="mini_lab" tests="7" failures="0" errors="7" time="T">
    <properties>
      <property name="title" value="Mini lab: the grader&apos;s test fixture"/>
      <property name="submission" value="<work>/mini_class/class/crashes.lua"/>
      <property name="score" value="0"/>
      <property name="max_score" value="10"/>
    </properties>
    <testcase name="adds" classname="mini_lab.arith" time="T">
      <properties>
        <property name="number" value="1.1"/>
        <property name="points" value="0"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
      <error message="Not graded: grader error: experiment &apos;arith&apos; failed in the lab&apos;s or the grader&apos;s code: the worker process of experiment &apos;arith&apos; died outside the solution&apos;s code, in the lab&apos;s or the grader&apos;s (the worker exited (status 7) without a complete result); hidden check &apos;adds other numbers&apos; could not be judged" type="grader">Not graded: grader error: experiment &apos;arith&apos; failed in the lab&apos;s or the grader&apos;s code: the worker process of experiment &apos;arith&apos; died outside the solution&apos;s code, in the lab&apos;s or the grader&apos;s (the worker exited (status 7) without a complete result); hidden check &apos;adds other numbers&apos; could not be judged</error>
    </testcase>
    <testcase name="adds twice" classname="mini_lab.arith" time="T">
      <properties>
        <property name="number" value="1.2"/>
        <property name="points" value="0"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="visible"/>
      </properties>
      <error message="Not graded: grader error: experiment &apos;arith&apos; failed in the lab&apos;s or the grader&apos;s code: the worker process of experiment &apos;arith&apos; died outside the solution&apos;s code, in the lab&apos;s or the grader&apos;s (the worker exited (status 7) without a complete result); hidden check &apos;adds other numbers&apos; could not be judged" type="grader">Not graded: grader error: experiment &apos;arith&apos; failed in the lab&apos;s or the grader&apos;s code: the worker process of experiment &apos;arith&apos; died outside the solution&apos;s code, in the lab&apos;s or the grader&apos;s (the worker exited (status 7) without a complete result); hidden check &apos;adds other numbers&apos; could not be judged</error>
    </testcase>
    <testcase name="adds other numbers" classname="mini_lab.arith" time="T">
      <properties>
        <property name="number" value="1.3"/>
        <property name="points" value="0"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="hidden"/>
      </properties>
      <error message="Not graded: grader error: experiment &apos;arith&apos; failed in the lab&apos;s or the grader&apos;s code: the worker process of experiment &apos;arith&apos; died outside the solution&apos;s code, in the lab&apos;s or the grader&apos;s (the worker exited (status 7) without a complete result); hidden check &apos;adds other numbers&apos; could not be judged" type="grader">Not graded: grader error: experiment &apos;arith&apos; failed in the lab&apos;s or the grader&apos;s code: the worker process of experiment &apos;arith&apos; died outside the solution&apos;s code, in the lab&apos;s or the grader&apos;s (the worker exited (status 7) without a complete result); hidden check &apos;adds other numbers&apos; could not be judged</error>
    </testcase>
    <testcase name="scales like the reference" classname="mini_lab.vector" time="T">
      <properties>
        <property name="number" value="2.1"/>
        <property name="points" value="0"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
      <error message="Not graded: grader error: experiment &apos;arith&apos; failed in the lab&apos;s or the grader&apos;s code: the worker process of experiment &apos;arith&apos; died outside the solution&apos;s code, in the lab&apos;s or the grader&apos;s (the worker exited (status 7) without a complete result); hidden check &apos;adds other numbers&apos; could not be judged" type="grader">Not graded: grader error: experiment &apos;arith&apos; failed in the lab&apos;s or the grader&apos;s code: the worker process of experiment &apos;arith&apos; died outside the solution&apos;s code, in the lab&apos;s or the grader&apos;s (the worker exited (status 7) without a complete result); hidden check &apos;adds other numbers&apos; could not be judged</error>
    </testcase>
    <testcase name="scales by another factor" classname="mini_lab.vector" time="T">
      <properties>
        <property name="number" value="2.2"/>
        <property name="points" value="0"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="after_due_date"/>
      </properties>
      <error message="Not graded: grader error: experiment &apos;arith&apos; failed in the lab&apos;s or the grader&apos;s code: the worker process of experiment &apos;arith&apos; died outside the solution&apos;s code, in the lab&apos;s or the grader&apos;s (the worker exited (status 7) without a complete result); hidden check &apos;adds other numbers&apos; could not be judged" type="grader">Not graded: grader error: experiment &apos;arith&apos; failed in the lab&apos;s or the grader&apos;s code: the worker process of experiment &apos;arith&apos; died outside the solution&apos;s code, in the lab&apos;s or the grader&apos;s (the worker exited (status 7) without a complete result); hidden check &apos;adds other numbers&apos; could not be judged</error>
    </testcase>
    <testcase name="settles" classname="mini_lab.control" time="T">
      <properties>
        <property name="number" value="3.1"/>
        <property name="points" value="0"/>
        <property name="max_points" value="2"/>
        <property name="visibility" value="visible"/>
      </properties>
      <error message="Not graded: grader error: experiment &apos;arith&apos; failed in the lab&apos;s or the grader&apos;s code: the worker process of experiment &apos;arith&apos; died outside the solution&apos;s code, in the lab&apos;s or the grader&apos;s (the worker exited (status 7) without a complete result); hidden check &apos;adds other numbers&apos; could not be judged" type="grader">Not graded: grader error: experiment &apos;arith&apos; failed in the lab&apos;s or the grader&apos;s code: the worker process of experiment &apos;arith&apos; died outside the solution&apos;s code, in the lab&apos;s or the grader&apos;s (the worker exited (status 7) without a complete result); hidden check &apos;adds other numbers&apos; could not be judged</error>
    </testcase>
    <testcase name="settles fast (partial credit)" classname="mini_lab.control" time="T">
      <properties>
        <property name="number" value="3.2"/>
        <property name="points" value="0"/>
        <property name="max_points" value="1"/>
        <property name="visibility" value="visible"/>
      </properties>
      <error message="Not graded: grader error: experiment &apos;arith&apos; failed in the lab&apos;s or the grader&apos;s code: the worker process of experiment &apos;arith&apos; died outside the solution&apos;s code, in the lab&apos;s or the grader&apos;s (the worker exited (status 7) without a complete result); hidden check &apos;adds other numbers&apos; could not be judged" type="grader">Not graded: grader error: experiment &apos;arith&apos; failed in the lab&apos;s or the grader&apos;s code: the worker process of experiment &apos;arith&apos; died outside the solution&apos;s code, in the lab&apos;s or the grader&apos;s (the worker exited (status 7) without a complete result); hidden check &apos;adds other numbers&apos; could not be judged</error>
    </testcase>
  </testsuite>
</testsuites>
