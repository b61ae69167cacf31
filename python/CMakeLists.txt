# The Python module `modloco`: the extension modloco._core and the package around it, laid out in
# ${PROJECT_BINARY_DIR}/python so that PYTHONPATH=build/python imports it (docs/python.md).
set(_pkg ${PROJECT_BINARY_DIR}/python/modloco)
pybind11_add_module(modloco_python MODULE src/module.cpp src/scenario.cpp src/world.cpp src/experiments.cpp)
set_target_properties(modloco_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${_pkg})
target_link_libraries(modloco_python PRIVATE modloco nlohmann_json::nlohmann_json)
target_compile_options(modloco_python PRIVATE -Wall -Wextra)

# the pure-Python files and the shipped presets (taken by name: modloco.preset("groups", "chain4")), copied at
# configure time; CMake reconfigures when one changes
file(GLOB _py_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/modloco/*.py ${CMAKE_CURRENT_SOURCE_DIR}/modloco/*.pyi
     ${CMAKE_CURRENT_SOURCE_DIR}/modloco/py.typed)
foreach(_f IN LISTS _py_files)
  get_filename_component(_n ${_f} NAME)
  configure_file(${_f} ${_pkg}/${_n} COPYONLY)
endforeach()
foreach(_kind IN ITEMS groups gaits sweeps)
  file(GLOB _data CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/data/${_kind}/*.json ${PROJECT_SOURCE_DIR}/data/${_kind}/*.toml)
  foreach(_f IN LISTS _data)
    get_filename_component(_n ${_f} NAME)
    configure_file(${_f} ${_pkg}/data/${_kind}/${_n} COPYONLY)
  endforeach()
endforeach()

if(MODLOCO_BUILD_TESTS)
  # unittest from the standard library, one ctest test per file, label "python"
  file(GLOB _py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(_t IN LISTS _py_tests)
    get_filename_component(_n ${_t} NAME_WE)
    string(REGEX REPLACE "^test_" "" _short ${_n})
    add_test(NAME python.${_short} COMMAND ${Python3_EXECUTABLE} -m unittest -v ${_n}
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    set_tests_properties(python.${_short} PROPERTIES LABELS python TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;MODLOCO_CLI=$<TARGET_FILE:modloco_cli>;MODLOCO_SOURCE_DIR=${PROJECT_SOURCE_DIR};MODLOCO_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/test_tmp")
  endforeach()
endif()
