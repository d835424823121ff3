# The sandbox's own tests: the worker (forked isolation), StudentState, and the attack corpus.
# They link the sandbox room alone (osclab_grader_sandbox, grader/sandbox/), not the rest of the
# grader. With OSCLAB_SANDBOX_MATRICES=OFF (or without the Lua bindings) the room's sources are
# compiled a second time, without vectors and matrices, into a library of the tests' own.
option(OSCLAB_SANDBOX_MATRICES "Build the sandbox tests with the Lua bindings' vectors and matrices" ON)
if(TARGET osclab_grader_sandbox AND OSCLAB_SANDBOX_MATRICES)
  set(sandbox_lib osclab_grader_sandbox)
else()
  file(GLOB sandbox_sources CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/grader/sandbox/*.cpp")
  add_library(osclab_sandbox_dev STATIC ${sandbox_sources})
  target_include_directories(osclab_sandbox_dev PUBLIC "${PROJECT_SOURCE_DIR}")
  target_link_libraries(osclab_sandbox_dev PUBLIC PkgConfig::LUA Eigen3::Eigen PRIVATE osclab_warnings)
  target_compile_definitions(osclab_sandbox_dev PUBLIC OSCLAB_SANDBOX_NO_MATRICES)
  set(sandbox_lib osclab_sandbox_dev)
endif()

add_executable(test_sandbox test_worker.cpp test_student_state.cpp test_attacks.cpp test_api_objects.cpp
    test_charged_work.cpp)
target_link_libraries(test_sandbox PRIVATE ${sandbox_lib} osclab_test_main PkgConfig::LUA osclab_warnings)
target_compile_definitions(test_sandbox PRIVATE
  OSCLAB_ATTACKS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/attacks"
  OSCLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  OSCLAB_BINARY_DIR="${PROJECT_BINARY_DIR}")
catch_discover_tests(test_sandbox)

add_executable(bench_sandbox bench_sandbox.cpp)
target_link_libraries(bench_sandbox PRIVATE ${sandbox_lib} PkgConfig::LUA osclab_warnings)

# End to end through the command: `osclab grade` on every attack against a fixture lab. Only
# when the executable is part of the build.
if(TARGET osclab)
  find_package(nlohmann_json 3 QUIET)
  add_executable(test_sandbox_grade test_grade_attacks.cpp)
  target_link_libraries(test_sandbox_grade PRIVATE osclab_test_main osclab_warnings)
  if(nlohmann_json_FOUND)
    target_link_libraries(test_sandbox_grade PRIVATE nlohmann_json::nlohmann_json)
  endif()
  target_compile_definitions(test_sandbox_grade PRIVATE
    OSCLAB_EXE="$<TARGET_FILE:osclab>"
    OSCLAB_SANDBOX_TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_dependencies(test_sandbox_grade osclab)
  catch_discover_tests(test_sandbox_grade)
endif()
