# The `osclab` command's tests: they run the built executable and read what it prints and writes.
find_package(nlohmann_json 3 REQUIRED)
add_executable(test_app test_command.cpp test_new_lab.cpp test_gradescope.cpp)
target_link_libraries(test_app PRIVATE osclab_test_main nlohmann_json::nlohmann_json)
target_compile_definitions(test_app PRIVATE
  OSCLAB_EXE="$<TARGET_FILE:osclab>"
  OSCLAB_FIXTURES="${PROJECT_SOURCE_DIR}/tests/grader/fixtures")
add_dependencies(test_app osclab)
catch_discover_tests(test_app)
