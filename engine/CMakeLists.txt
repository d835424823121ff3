# The engine: plain C++17 with Eigen at its interface and Simbody inside its .cpp files.
# OSCLAB_ENGINE_CORE_ONLY leaves out engine/controllers (a build dir for work on the core while the
# controllers change; nothing else builds against such a library).
option(OSCLAB_ENGINE_CORE_ONLY "Build osclab_engine without engine/controllers/*.cpp" OFF)
set(engine_globs "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
if(NOT OSCLAB_ENGINE_CORE_ONLY)
  list(APPEND engine_globs "${CMAKE_CURRENT_SOURCE_DIR}/controllers/*.cpp")
endif()
file(GLOB engine_sources CONFIGURE_DEPENDS ${engine_globs})
add_library(osclab_engine STATIC ${engine_sources})
target_include_directories(osclab_engine PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/..")
target_link_libraries(osclab_engine PUBLIC Eigen3::Eigen PRIVATE SimTKsimbody urdfdom::urdfdom_model "${TINYXML_LIBRARY}"
                      osclab_warnings)
target_include_directories(osclab_engine PRIVATE "${TINYXML_INCLUDE_DIR}")
# Debian's libSimTKcommon is built without NDEBUG, and the layout of SimTK::StateImpl (inline in
# its headers) depends on NDEBUG: a Release/RelWithDebInfo translation unit with -DNDEBUG
# corrupts memory in realizeTopology(). Undo -DNDEBUG for the engine (it also keeps Eigen's
# bounds checks on in the engine).
target_compile_options(osclab_engine PRIVATE -UNDEBUG)

# Simbody.h costs ~2.5 s per translation unit; a precompiled header brings the files that use it
# (those including engine/simbody_system.hpp) to about 1 s. The other sources do not see Simbody.
set(engine_simbody_sources simbody_system.cpp model.cpp simulation.cpp view.cpp)
list(TRANSFORM engine_simbody_sources PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/")
target_precompile_headers(osclab_engine PRIVATE <Simbody.h>)
foreach(src ${engine_sources})
  if(NOT src IN_LIST engine_simbody_sources)
    set_source_files_properties("${src}" PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
  endif()
endforeach()
