# Benchmarks (issue 7): `cmake --build <build> --target osclab_bench && <build>/bench/osclab_bench`.
add_executable(osclab_bench bench_engine.cpp)
target_link_libraries(osclab_bench PRIVATE osclab_engine osclab_warnings)
