# The grader's outputs, byte for byte: a fixed set of submissions graded with `osclab grade`
# (and one practice run) exactly as an instructor types it, from the source tree, and every file
# and stream it writes compared with the fixture of the same name in tests/app/golden/.
#
# THE FIXTURES ARE THE OUTPUTS OF THE CODE BEFORE THE RESTRUCTURING OF ISSUE 23 (main at 44b08b7:
# the grader in one folder, its long functions whole). They hold what the reports, the gradebook
# and the practice run said then. Regenerate them (tools/update-golden-outputs.sh) only when an
# output is MEANT to change, and say in the commit which output changed and why; a refactoring
# that needs them regenerated has changed behaviour.
#
# Run by ctest (tests/app/CMakeLists.txt, test `grade.golden_outputs`) as
#   cmake -DOSCLAB=<osclab> -DSOURCE=<source tree> -DWORK=<scratch folder> -P golden_outputs.cmake
# and by the regenerate script with -DUPDATE=ON, which writes the fixtures instead of comparing.
#
# What is compared, after the normalisation below:
#   <case>/stdout.txt, <case>/stderr.txt   what the command printed
#   <case>/results.json, <case>/junit.xml  the reports of one submission (--json, --junit)
#   <case>/gradebook.csv                   a class's gradebook (--gradebook)
#   <case>/<student>.json, .xml            each student's reports (--json-dir, --junit-dir)
#   exit_codes.txt                         every case's exit code
#
# Normalisation (the only differences two correct runs may show), applied to every file:
#   1. the scratch folder's path              -> <work>    (the test's temporary folder: absolute,
#      or relative to the source tree when it lies inside it, as osclab shows such paths)
#   2. the source tree's absolute path        -> <source>  (where the checkout is)
#   3. results.json's "execution_time": <number>  -> "execution_time": T
#   4. JUnit's time="<number>"                    -> time="T"
# Nothing else is rewritten: scores, statuses, check outputs (with their numbers), reasons and
# the text report must be the same bytes. The cases are chosen to be quick (about a minute on
# two busy cores); the score of every lab's reference, starter and wrong solutions is held, check
# by check, by the labs' harness (tests/labs/scores.tsv).
cmake_minimum_required(VERSION 3.19)

foreach(var OSCLAB SOURCE WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "golden_outputs.cmake: -D${var}=... is required")
  endif()
endforeach()
set(golden "${SOURCE}/tests/app/golden")
# osclab shows a path inside the current folder (the source tree) relative to it.
file(RELATIVE_PATH work_in_source "${SOURCE}" "${WORK}")
if(work_in_source MATCHES "^\\.\\./" OR IS_ABSOLUTE "${work_in_source}")
  set(work_in_source "")
endif()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}/out")

set(exit_codes "")
set(problems "")

# The normalised text of FILE (rules 1-4 above).
function(normalised file outvar)
  file(READ "${file}" text)
  string(REPLACE "${WORK}" "<work>" text "${text}")
  if(NOT work_in_source STREQUAL "")
    string(REPLACE "${work_in_source}" "<work>" text "${text}")
  endif()
  string(REPLACE "${SOURCE}" "<source>" text "${text}")
  string(REGEX REPLACE "\"execution_time\": [0-9.eE+-]+" "\"execution_time\": T" text "${text}")
  string(REGEX REPLACE "time=\"[0-9.eE+-]+\"" "time=\"T\"" text "${text}")
  set(${outvar} "${text}" PARENT_SCOPE)
endfunction()

# Compares (or, with UPDATE, writes) one output: FILE as written by the run, NAME its fixture.
function(compare file name)
  if(NOT EXISTS "${file}")
    set(problems "${problems}${name}: the run wrote no ${file}\n" PARENT_SCOPE)
    return()
  endif()
  normalised("${file}" actual)
  if(UPDATE)
    file(WRITE "${golden}/${name}" "${actual}")
    return()
  endif()
  set(mine "${WORK}/out/${name}")
  file(WRITE "${mine}" "${actual}")
  if(NOT EXISTS "${golden}/${name}")
    set(problems "${problems}${name}: no fixture tests/app/golden/${name} (new output? see the header)\n" PARENT_SCOPE)
    return()
  endif()
  file(READ "${golden}/${name}" expected)
  if(NOT actual STREQUAL expected)
    execute_process(COMMAND diff -u "${golden}/${name}" "${mine}" OUTPUT_VARIABLE d)
    set(problems "${problems}${name} differs from its fixture:\n${d}\n" PARENT_SCOPE)
  endif()
endfunction()

# Runs `osclab ARGS...` from the source tree as case NAME: its stdout and stderr are outputs,
# and its exit code goes to exit_codes.txt.
function(run_case name)
  file(MAKE_DIRECTORY "${WORK}/${name}")
  execute_process(COMMAND "${OSCLAB}" ${ARGN} WORKING_DIRECTORY "${SOURCE}" RESULT_VARIABLE rc
                  OUTPUT_FILE "${WORK}/${name}/stdout.txt" ERROR_FILE "${WORK}/${name}/stderr.txt")
  set(exit_codes "${exit_codes}${name}: ${rc}\n" PARENT_SCOPE)
  compare("${WORK}/${name}/stdout.txt" "${name}/stdout.txt")
  compare("${WORK}/${name}/stderr.txt" "${name}/stderr.txt")
  set(problems "${problems}" PARENT_SCOPE)
endfunction()

# A class folder WORK/<name>/class with one <student>.lua per STUDENT=FILE pair (FILE relative to
# the source tree), graded with --gradebook, --json-dir and --junit-dir.
function(class_case name lab)
  set(class "${WORK}/${name}/class")
  file(MAKE_DIRECTORY "${class}")
  set(students "")
  foreach(pair ${ARGN})
    string(REPLACE "=" ";" parts "${pair}")
    list(GET parts 0 student)
    list(GET parts 1 source)
    configure_file("${SOURCE}/${source}" "${class}/${student}.lua" COPYONLY)
    list(APPEND students "${student}")
  endforeach()
  run_case("${name}" grade "${lab}" "${class}" --gradebook "${WORK}/${name}/gradebook.csv"
           --json-dir "${WORK}/${name}/json" --junit-dir "${WORK}/${name}/junit" --jobs 2 --no-progress)
  compare("${WORK}/${name}/gradebook.csv" "${name}/gradebook.csv")
  foreach(student ${students})
    compare("${WORK}/${name}/json/${student}.json" "${name}/${student}.json")
    compare("${WORK}/${name}/junit/${student}.xml" "${name}/${student}.xml")
  endforeach()
  set(exit_codes "${exit_codes}" PARENT_SCOPE)
  set(problems "${problems}" PARENT_SCOPE)
endfunction()

# One submission graded alone, with --json and --junit.
function(single_case name lab submission)
  run_case("${name}" grade "${lab}" "${submission}" --json "${WORK}/${name}/results.json"
           --junit "${WORK}/${name}/junit.xml" ${ARGN})
  compare("${WORK}/${name}/results.json" "${name}/results.json")
  compare("${WORK}/${name}/junit.xml" "${name}/junit.xml")
  set(exit_codes "${exit_codes}" PARENT_SCOPE)
  set(problems "${problems}" PARENT_SCOPE)
endfunction()

set(mini "tests/grader/fixtures/mini_lab.lua")
set(subs "tests/grader/fixtures/subs")

# The grader's fixture lab (visible, hidden and after-due-date checks, a check against the
# reference, partial credit) with a class in every state a row can be in that is quick to reach:
# full marks, the starter, a syntax error, a runtime error, a return value that cannot cross, a
# missing function, a worker that dies.
class_case(mini_class "${mini}"
  "reference=tests/grader/fixtures/mini_solution.lua"
  "starter=tests/grader/fixtures/mini_starter.lua"
  "syntax_error=${subs}/syntax_error.lua"
  "runtime_error=${subs}/runtime_error.lua"
  "wrong_type=${subs}/wrong_type.lua"
  "missing_scale=${subs}/missing_scale.lua"
  "crashes=${subs}/crashes.lua")

# A real lab's class: its reference, its starter and two of its wrong solutions.
class_case(lab02_class labs/02_computed_torque.lua
  "reference=solutions/02_computed_torque.lua"
  "starter=starters/02_computed_torque.lua"
  "no_gravity=tests/labs/wrong/02_computed_torque/no_gravity.lua"
  "kv_sign=tests/labs/wrong/02_computed_torque/kv_sign.lua")

# One submission at a time: the text report on stdout, results.json and JUnit.
single_case(mini_syntax_error "${mini}" "${subs}/syntax_error.lua")
single_case(mini_runtime_error "${mini}" "${subs}/runtime_error.lua")
single_case(lab09_missing_mu labs/09_spatial_osc.lua tests/labs/wrong/09_spatial_osc/missing_mu.lua --jobs 2)
single_case(lab05_reference labs/05_joint_space_ik.lua solutions/05_joint_space_ik.lua --jobs 2)

# Practice runs: the table, the notes (a singular pose crossed; an error and the checks it
# cost; what the code printed), the lab's summary lines, the visible checks, the files written.
run_case(practice_lab03_wrong labs/03_jacobian_transpose.lua
         --solution tests/labs/wrong/03_jacobian_transpose/jacobian_unit_lengths.lua --out "${WORK}/practice03" --no-report)
run_case(practice_mini_runtime_error "${mini}" --solution "${subs}/runtime_error.lua" --out "${WORK}/practice_mini" --no-report)

set(codes_file "${WORK}/exit_codes.txt")
file(WRITE "${codes_file}" "${exit_codes}")
compare("${codes_file}" "exit_codes.txt")

if(UPDATE)
  message(STATUS "golden outputs written to ${golden}")
elseif(problems)
  message(FATAL_ERROR "the grader's outputs differ from tests/app/golden (fixtures of the code before issue 23's "
                      "restructuring; regenerate only for a change meant to be seen: tools/update-golden-outputs.sh):\n${problems}")
else()
  message(STATUS "every output matches its fixture in tests/app/golden")
endif()
