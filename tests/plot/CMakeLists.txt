find_package(PNG REQUIRED)
add_executable(test_plot test_plot.cpp test_plot3d.cpp)
target_link_libraries(test_plot PRIVATE osclab_plot osclab_test_main PNG::PNG osclab_warnings)
catch_discover_tests(test_plot)

# The Lua side (lua_bindings/wrap_plot.cpp), once the bindings build with plots.
if(TARGET osclab_lua AND EXISTS "${PROJECT_SOURCE_DIR}/lua_bindings/wrap_plot.cpp")
  add_executable(test_plot_lua test_plot_lua.cpp)
  target_link_libraries(test_plot_lua PRIVATE osclab_lua osclab_plot osclab_test_main PNG::PNG osclab_warnings)
  # The 3-D picture of docs/plots.md is copied there by tools/update-docs-screenshots.sh.
  target_compile_definitions(test_plot_lua PRIVATE OSCLAB_SCREENSHOT_DIR="${PROJECT_BINARY_DIR}/screenshots")
  catch_discover_tests(test_plot_lua)
endif()
