# The Lua 5.4 API over the engine (wrap_*.cpp, one per exposed type, over runtime.cpp).
# wrap_plot.cpp (the plot helper's) joins the glob when it exists, and enables openPlots.
file(GLOB lua_binding_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_library(osclab_lua STATIC ${lua_binding_sources})
target_include_directories(osclab_lua PUBLIC "${PROJECT_SOURCE_DIR}")
# osclab.labkit is written in Lua (labkit.lua) and embedded as a raw string (labkit.cpp).
file(READ "${CMAKE_CURRENT_SOURCE_DIR}/labkit.lua" OSCLAB_LABKIT_SOURCE)
configure_file(labkit_source.inc.in "${CMAKE_CURRENT_BINARY_DIR}/labkit_source.inc" @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/labkit.lua")
target_include_directories(osclab_lua PRIVATE "${CMAKE_CURRENT_BINARY_DIR}")
target_link_libraries(osclab_lua PUBLIC osclab_engine PkgConfig::LUA PRIVATE osclab_warnings)
target_compile_definitions(osclab_lua PRIVATE OSCLAB_VERSION="${PROJECT_VERSION}")
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/wrap_plot.cpp")
  target_compile_definitions(osclab_lua PRIVATE OSCLAB_HAVE_PLOTS)
  if(TARGET osclab_plot)
    target_link_libraries(osclab_lua PUBLIC osclab_plot)
  endif()
endif()
