# Tests of the Lua API: Catch2 tests running snippets, and Lua test scripts run by osclab_lua_test.
add_executable(osclab_lua_test osclab_lua_test.cpp)
target_link_libraries(osclab_lua_test PRIVATE osclab_lua)

file(GLOB lua_binding_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
add_executable(test_lua_bindings ${lua_binding_tests})
target_link_libraries(test_lua_bindings PRIVATE osclab_lua osclab_test_main)
target_compile_definitions(test_lua_bindings PRIVATE
  OSCLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}" OSCLAB_TEST_OUT="${CMAKE_CURRENT_BINARY_DIR}/out")
catch_discover_tests(test_lua_bindings)

file(GLOB lua_scripts CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_test.lua")
foreach(script ${lua_scripts})
  get_filename_component(name "${script}" NAME_WE)
  add_test(NAME lua.${name} COMMAND osclab_lua_test "${script}" --out "${CMAKE_CURRENT_BINARY_DIR}/out_${name}")
endforeach()
