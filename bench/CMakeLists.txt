add_executable(gridnav_bench_pieces bench_pieces.cpp)
target_link_libraries(gridnav_bench_pieces PRIVATE gridnav::core)
# The pieces are internal kernels: this tool reads the library's private headers.
target_include_directories(gridnav_bench_pieces PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src)
