# The labs' harness: for every labs/<id>.lua, discovered when the tree is configured (so labs
# added by anyone are covered without editing this file):
#   lab.<id>.runs        `osclab labs/<id>.lua --out <tmp>` exits 0
#   lab.<id>.reference   `osclab grade` gives solutions/<id>.lua every point
#   lab.<id>.starter     starters/<id>.lua runs without crashing and gets what its header declares
#                        (zero by default: it leaves everything unimplemented)
#   lab.<id>.wrong.<w>   every tests/labs/wrong/<id>/<w>.lua gets exactly the score (and fails
#                        exactly the checks) its header declares
# and the three grading tests (reference, starter, wrong) also hold the submission's row of
# scores.tsv: its score, status and every check's points as before issue 23's restructuring.
# The driver is lab_test.cmake (cmake -P, no Python); the header convention is in README.md.
if(NOT TARGET osclab)
  message(STATUS "tests/labs: no 'osclab' target yet (app/ missing); lab tests skipped")
  return()
endif()

set(lab_driver "${CMAKE_CURRENT_SOURCE_DIR}/lab_test.cmake")
file(GLOB lab_scripts CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/labs/*.lua")
# Wrong solutions are globbed too, so adding one re-runs the configure step.
file(GLOB_RECURSE wrong_solutions CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/wrong/*.lua")

function(add_lab_test name mode lab)
  # Remaining args: extra -D definitions.
  add_test(NAME "${name}"
           COMMAND "${CMAKE_COMMAND}" "-DOSCLAB=$<TARGET_FILE:osclab>" "-DLAB=${lab}"
                   "-DWORK=${CMAKE_CURRENT_BINARY_DIR}/work/${name}" "-DMODE=${mode}" ${ARGN}
                   -P "${lab_driver}")
  # Grading runs the reference and the solution in forked workers: a few seconds to a minute.
  set_tests_properties("${name}" PROPERTIES LABELS "labs" TIMEOUT 900)
endfunction()

foreach(lab ${lab_scripts})
  get_filename_component(id "${lab}" NAME_WE)
  set(solution "${PROJECT_SOURCE_DIR}/solutions/${id}.lua")
  set(starter "${PROJECT_SOURCE_DIR}/starters/${id}.lua")

  add_lab_test("lab.${id}.runs" run "${lab}")
  add_lab_test("lab.${id}.reference" grade "${lab}" "-DSOLUTION=${solution}" "-DEXPECT_DEFAULT=full" "-DROW=reference")
  add_lab_test("lab.${id}.starter_runs" practice "${lab}" "-DSOLUTION=${starter}")
  add_lab_test("lab.${id}.starter" grade "${lab}" "-DSOLUTION=${starter}" "-DEXPECT_DEFAULT=0" "-DROW=starter")

  foreach(wrong ${wrong_solutions})
    get_filename_component(dir "${wrong}" DIRECTORY)
    get_filename_component(dir "${dir}" NAME)
    if(dir STREQUAL id)
      get_filename_component(w "${wrong}" NAME_WE)
      add_lab_test("lab.${id}.wrong.${w}" grade "${lab}" "-DSOLUTION=${wrong}" "-DEXPECT_DEFAULT=required" "-DROW=wrong/${w}")
    endif()
  endforeach()
endforeach()

# A wrong solution filed under a folder that names no lab is a mistake worth a failing test.
foreach(wrong ${wrong_solutions})
  get_filename_component(dir "${wrong}" DIRECTORY)
  get_filename_component(dir "${dir}" NAME)
  if(NOT EXISTS "${PROJECT_SOURCE_DIR}/labs/${dir}.lua")
    get_filename_component(w "${wrong}" NAME_WE)
    # The driver fails with "lab script not found: labs/<dir>.lua".
    add_lab_test("lab.orphan.${dir}.${w}" grade "${PROJECT_SOURCE_DIR}/labs/${dir}.lua" "-DSOLUTION=${wrong}")
  endif()
endforeach()

# Mutation scores (osclab mutants, docs/authoring.md "How strong are the checks?"):
#   lab.<id>.mutation_score   `osclab mutants labs/<id>.lua --min-score S` exits 0, with S the
#                             lab's score in docs/authoring.md's table "The labs' mutation scores"
# The docs' table is read here, so the score the docs state is the one the test holds the lab
# to. Grading every mutant takes minutes per lab (docs/performance.md), so these tests are
# registered only with -DOSCLAB_MUTATION_TESTS=ON (.ci/run turns it on after the suite) and
# carry the label "mutation": ctest -L mutation.
if(OSCLAB_MUTATION_TESTS)
  file(STRINGS "${PROJECT_SOURCE_DIR}/docs/authoring.md" score_rows REGEX "^\\| `[0-9A-Za-z_]+` \\| [0-9]+ \\|")
  foreach(lab ${lab_scripts})
    get_filename_component(id "${lab}" NAME_WE)
    set(score "")
    foreach(row ${score_rows})
      if(row MATCHES "^\\| `${id}` \\| [0-9]+ \\| [0-9]+ \\| [0-9]+ \\| ([0-9.]+) % \\|")
        set(score "${CMAKE_MATCH_1}")
      endif()
    endforeach()
    if(score STREQUAL "")
      # A lab without a declared score is a test that fails saying so.
      add_test(NAME "lab.${id}.mutation_score"
               COMMAND "${CMAKE_COMMAND}" -E echo "no mutation score for ${id} in docs/authoring.md's table")
      set_tests_properties("lab.${id}.mutation_score" PROPERTIES LABELS "mutation" WILL_FAIL TRUE)
      # WILL_FAIL inverts a passing echo into a failure: the message is the reason.
    else()
      add_test(NAME "lab.${id}.mutation_score"
               COMMAND "$<TARGET_FILE:osclab>" mutants "${lab}" --min-score "${score}" --jobs 2 --no-progress)
      set_tests_properties("lab.${id}.mutation_score" PROPERTIES LABELS "mutation" TIMEOUT 1800 RUN_SERIAL TRUE)
    endif()
  endforeach()
endif()
