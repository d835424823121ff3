# The grader: lab loading, experiment runs in forked workers, the student sandbox, grading and
# its reports. Globbed so the sandbox's files (student_state.cpp, worker.cpp) are picked up.
find_package(nlohmann_json 3 REQUIRED)
file(GLOB grader_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
# Until the sandbox's student_state.cpp lands, a minimal stand-in of ours (never both at once).
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/student_state.cpp")
  list(FILTER grader_sources EXCLUDE REGEX "student_state_fallback\\.cpp$")
endif()
add_library(osclab_grader STATIC ${grader_sources})
target_include_directories(osclab_grader PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(osclab_grader PUBLIC osclab_lua osclab_report PkgConfig::LUA nlohmann_json::nlohmann_json
                      PRIVATE osclab_warnings)
