# The grader's tests: lab loading, grading, reports, batches, zip. Fixtures in fixtures/.
add_executable(test_grader test_lab.cpp test_grading.cpp test_reports.cpp test_batch.cpp test_zip.cpp test_practice.cpp test_faults.cpp
               test_untrusted.cpp test_mutants.cpp test_mutant_listing.cpp test_messages.cpp test_hidden.cpp test_blame.cpp)
target_link_libraries(test_grader PRIVATE osclab_test_main osclab_grader)
target_compile_definitions(test_grader PRIVATE OSCLAB_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures"
                                              OSCLAB_SOURCE_TREE="${PROJECT_SOURCE_DIR}")
catch_discover_tests(test_grader)

# Writes the mutant listing test_mutant_listing.cpp compares with (list_mutants.cpp says how).
add_executable(list_mutants list_mutants.cpp)
target_link_libraries(list_mutants PRIVATE osclab_grader_mutator osclab_warnings)
