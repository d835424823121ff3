# The `osclab` command's tests: they run the built executable and read what it prints and writes.
find_package(nlohmann_json 3 REQUIRED)
add_executable(test_app test_command.cpp test_new_lab.cpp test_gradescope.cpp test_setup_script.cpp test_front_end.cpp
               test_faults.cpp test_untrusted.cpp test_mutants.cpp test_repl.cpp test_hostile.cpp)
target_link_libraries(test_app PRIVATE osclab_test_main nlohmann_json::nlohmann_json)
# The front end (OSCLAB_EXE), the core, and what test_front_end.cpp needs to install them.
target_compile_definitions(test_app PRIVATE
  OSCLAB_EXE="$<TARGET_FILE:osclab>"
  OSCLAB_CORE_EXE="$<TARGET_FILE:osclab_core>"
  OSCLAB_CORE_FROM_BINDIR="$<TARGET_PROPERTY:osclab,OSCLAB_CORE_FROM_BINDIR>"
  OSCLAB_EXPECTED_VERSION="${PROJECT_VERSION}"
  OSCLAB_CMAKE="${CMAKE_COMMAND}"
  OSCLAB_BINARY_DIR="${PROJECT_BINARY_DIR}"
  OSCLAB_INSTALL_BINDIR="${CMAKE_INSTALL_FULL_BINDIR}"
  OSCLAB_FIXTURES="${PROJECT_SOURCE_DIR}/tests/grader/fixtures"
  OSCLAB_SOURCE_TREE="${PROJECT_SOURCE_DIR}")
add_dependencies(test_app osclab)
catch_discover_tests(test_app)

# The grader's outputs byte for byte (results.json, JUnit, gradebooks, text reports, practice runs)
# against tests/app/golden/: the fixtures of the code before issue 23's restructuring (see the
# driver's header for what is compared and the normalisation; tools/update-golden-outputs.sh
# regenerates them, only for an output meant to change).
add_test(NAME grade.golden_outputs
         COMMAND "${CMAKE_COMMAND}" "-DOSCLAB=$<TARGET_FILE:osclab>" "-DSOURCE=${PROJECT_SOURCE_DIR}"
                 "-DWORK=${CMAKE_CURRENT_BINARY_DIR}/golden_work" -P "${CMAKE_CURRENT_SOURCE_DIR}/golden_outputs.cmake")
set_tests_properties(grade.golden_outputs PROPERTIES TIMEOUT 600 LABELS "golden")
