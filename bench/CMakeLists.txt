# Benchmarks (Google Benchmark): never run by ctest; `./build/bench/modloco_bench`
find_package(benchmark REQUIRED)
add_executable(modloco_bench world_bench.cpp)
target_link_libraries(modloco_bench PRIVATE modloco benchmark::benchmark PkgConfig::ODE)
target_include_directories(modloco_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(modloco_bench PRIVATE dDOUBLE MODLOCO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# the fast model's validation against the reference (docs/performance.md); bench/validate_fast.sh drives it
add_executable(modloco_validate_fast validate_fast.cpp)
target_link_libraries(modloco_validate_fast PRIVATE modloco nlohmann_json::nlohmann_json)
target_include_directories(modloco_validate_fast PRIVATE ${PROJECT_SOURCE_DIR}/src)

# why the phase encoding's genomes fail the network pre-test (docs/locomotion.md, "ga-phase")
add_executable(modloco_phase_pretest phase_pretest.cpp)
target_link_libraries(modloco_phase_pretest PRIVATE modloco)
# diagnostics of the fast model's docking bias (docs/performance.md, "Why the fast model docked more")
add_executable(modloco_fastbias_probe fastbias_probe.cpp)
target_link_libraries(modloco_fastbias_probe PRIVATE modloco nlohmann_json::nlohmann_json)
# probes of the oscillator networks: stale derivative, regulation on a ring, runaway weights, the phase rule
# (docs/oscillators.md)
add_executable(modloco_cpg_bench cpg_bench.cpp)
target_link_libraries(modloco_cpg_bench PRIVATE modloco)
# evaluations per core-hour on ODE and on MuJoCo, chain4 and chain8 (docs/mujoco.md, "Throughput")
add_executable(modloco_engine_bench engine_bench.cpp)
target_link_libraries(modloco_engine_bench PRIVATE modloco)
target_compile_definitions(modloco_engine_bench PRIVATE MODLOCO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# how still a loaded dock and a braked module stay, per solver and hold rule (docs/model.md, "Holding still")
add_executable(modloco_hold_probe hold_probe.cpp)
target_link_libraries(modloco_hold_probe PRIVATE modloco nlohmann_json::nlohmann_json)

# honest evaluations per core-hour on ODE before and after the wall and step-check changes, with the verdicts of a
# validation set (docs/performance.md, "Evaluations per core-hour")
add_executable(modloco_eval_throughput eval_throughput.cpp)
target_link_libraries(modloco_eval_throughput PRIVATE modloco nlohmann_json::nlohmann_json)
target_include_directories(modloco_eval_throughput PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(modloco_eval_throughput PRIVATE MODLOCO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
