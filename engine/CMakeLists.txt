# The engine: plain C++17 with Eigen at its interface and Simbody inside its .cpp files.
file(GLOB engine_sources CONFIGURE_DEPENDS
  "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp"
  "${CMAKE_CURRENT_SOURCE_DIR}/controllers/*.cpp")
add_library(osclab_engine STATIC ${engine_sources})
target_include_directories(osclab_engine PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(osclab_engine PUBLIC Eigen3::Eigen PRIVATE SimTKsimbody osclab_warnings)
