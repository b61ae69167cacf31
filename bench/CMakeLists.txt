# Benchmarks (Google Benchmark): never run by ctest; `./build/bench/modloco_bench`
find_package(benchmark REQUIRED)
add_executable(modloco_bench world_bench.cpp)
target_link_libraries(modloco_bench PRIVATE modloco benchmark::benchmark PkgConfig::ODE)
target_include_directories(modloco_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(modloco_bench PRIVATE dDOUBLE)
