# Plots drawn by gnuplot (run as a child process at plot time; not needed to build).
add_library(osclab_plot STATIC plot.cpp plot3d.cpp gnuplot.cpp)
target_include_directories(osclab_plot PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(osclab_plot PUBLIC osclab_engine Eigen3::Eigen PRIVATE osclab_warnings)
