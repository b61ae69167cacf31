# Fuzz targets, one per loader (docs/hardening.md). Each <name>_fuzz.cpp defines LLVMFuzzerTestOneInput.
#   MODLOCO_FUZZ=ON (clang):  fuzz_<name>, a libFuzzer program (fuzz/run.sh runs them)
#   tests on (any compiler):  fuzz_<name>_replay, run by ctest over data/fuzz/<name>/ (seeds and regressions)
# The number after each name is how many inputs of its corpus the replay must see accepted: a guard against seed
# corpora that a format change has made useless (every input refused at the first check).
set(MODLOCO_FUZZ_TARGETS config:7 world:5 checkpoint:5 trajectory:2 sweep:4 sweep_record:19)

foreach(entry ${MODLOCO_FUZZ_TARGETS})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 min_accepted)
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/${name}_fuzz.cpp)
  set(corpus ${PROJECT_SOURCE_DIR}/data/fuzz/${name})
  if(MODLOCO_FUZZ)
    add_executable(fuzz_${name} ${src})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    list(APPEND _fuzz_programs fuzz_${name})
  endif()
  if(MODLOCO_BUILD_TESTS)
    add_executable(fuzz_${name}_replay ${src} ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp)
    list(APPEND _fuzz_programs fuzz_${name}_replay)
    # git keeps no empty folder: a target without regressions yet has only its seeds
    set(dirs ${corpus}/seeds)
    if(EXISTS ${corpus}/regressions)
      list(APPEND dirs ${corpus}/regressions)
    endif()
    add_test(NAME fuzz.${name}.replay COMMAND fuzz_${name}_replay --min-accepted ${min_accepted} ${dirs})
    # under MODLOCO_SANITIZE: the one known leak inside Boost (lsan.supp, docs/hardening.md)
    set_tests_properties(fuzz.${name}.replay PROPERTIES TIMEOUT 300
      ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
  endif()
endforeach()

foreach(t ${_fuzz_programs})
  target_link_libraries(${t} PRIVATE modloco nlohmann_json::nlohmann_json)
  target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${t} PRIVATE MODLOCO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
