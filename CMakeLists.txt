cmake_minimum_required(VERSION 3.25)
project(modloco VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

# tests, benchmarks and the viewer only when modloco is the top-level project
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(_modloco_top ON)
else()
  set(_modloco_top OFF)
endif()
option(MODLOCO_BUILD_TESTS "Build the GoogleTest suite" ${_modloco_top})
option(MODLOCO_BUILD_BENCH "Build the Google Benchmark programs" ${_modloco_top})
option(MODLOCO_WARNINGS_AS_ERRORS "Treat warnings as errors" OFF)

# hardening builds (docs/hardening.md). MODLOCO_SANITIZE: ASan + UBSan for everything built here (library,
# command line, tests), any UB fatal. MODLOCO_FUZZ: the libFuzzer targets of fuzz/ (clang only), with the library
# built for coverage under the same sanitizers; toml++ is then compiled from its headers so its parser is
# instrumented too.
option(MODLOCO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MODLOCO_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang)" OFF)
if(MODLOCO_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "MODLOCO_FUZZ needs clang for libFuzzer: -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++")
endif()
if(MODLOCO_SANITIZE OR MODLOCO_FUZZ)
  add_compile_options(-fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=undefined,float-cast-overflow
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined,float-cast-overflow)
  # Eigen stops trusting malloc's alignment when it sees __SANITIZE_ADDRESS__ (GCC) and then frees through its own
  # header byte, while Debian's libpagmo (built without ASan) allocated the same vectors (pagmo::cmaes) with plain
  # malloc: ASan reports that free as a heap-buffer-overflow. ASan's malloc is 16-byte aligned on x86-64, as
  # glibc's, so Eigen may keep trusting it and both sides agree again.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  if(MODLOCO_FUZZ)
    add_compile_options(-fsanitize=fuzzer-no-link)
  endif()
endif()

include(GNUInstallDirs)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
find_package(GSL REQUIRED)
find_package(tomlplusplus REQUIRED)
if(MODLOCO_FUZZ)
  # header-only toml++: the same parser, built here with coverage and sanitizers
  set_target_properties(tomlplusplus::tomlplusplus PROPERTIES INTERFACE_COMPILE_OPTIONS "-DTOML_HEADER_ONLY=1")
endif()
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Pagmo REQUIRED)

# the library: every .cpp under src/ (one folder per subsystem)
file(GLOB_RECURSE MODLOCO_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(modloco ${MODLOCO_SOURCES})
add_library(modloco::modloco ALIAS modloco)
target_include_directories(modloco
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_BINARY_DIR}/generated)
# dDOUBLE: Debian's libode is the double-precision build
target_compile_definitions(modloco PRIVATE dDOUBLE)
target_link_libraries(modloco
  PRIVATE PkgConfig::ODE GSL::gsl tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json Threads::Threads
          ZLIB::ZLIB Pagmo::pagmo)
target_compile_options(modloco PRIVATE -Wall -Wextra -Wpedantic $<$<BOOL:${MODLOCO_WARNINGS_AS_ERRORS}>:-Werror>)
set_target_properties(modloco PROPERTIES POSITION_INDEPENDENT_CODE ON)

# MuJoCo is optional: with it, world.engine = "mujoco" runs a group's locomotion on MuJoCo 2.2 (docs/mujoco.md).
# Only src/engine/mujoco includes its headers; without it that folder is left out of the library.
find_package(mujoco CONFIG QUIET)
option(MODLOCO_MUJOCO "Build the MuJoCo backend when MuJoCo is found (Debian: libmujoco-dev)" ON)
if(MODLOCO_MUJOCO AND mujoco_FOUND)
  # Debian's libmujoco-dev 2.2.2 names /usr/include/libqhull_r/ among its include folders without depending on
  # the package that has it (libqhull-dev); CMake refuses a target with a missing folder, and MuJoCo's own
  # headers need none of qhull's: keep the folders that exist
  get_target_property(_mujoco_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
  set(_mujoco_keep)
  foreach(_d IN LISTS _mujoco_inc)
    if(EXISTS "${_d}")
      list(APPEND _mujoco_keep "${_d}")
    endif()
  endforeach()
  set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mujoco_keep}")
  target_link_libraries(modloco PRIVATE mujoco::mujoco)
  target_compile_definitions(modloco PRIVATE MODLOCO_HAVE_MUJOCO=1)
  set(MODLOCO_HAVE_MUJOCO ON)
else()
  set(MODLOCO_HAVE_MUJOCO OFF)
  get_target_property(_modloco_sources modloco SOURCES)
  list(FILTER _modloco_sources INCLUDE REGEX "/src/engine/mujoco/")
  set_source_files_properties(${_modloco_sources} PROPERTIES HEADER_FILE_ONLY ON)
  target_compile_definitions(modloco PRIVATE MODLOCO_HAVE_MUJOCO=0)
  if(MODLOCO_MUJOCO)
    message(STATUS "modloco: MuJoCo not found (Debian: libmujoco-dev): world.engine = \"mujoco\" is unavailable")
  endif()
endif()

# MPI is optional: with it, `mpirun -np N modloco sweep` spreads runs over ranks (docs/sweeps.md)
option(MODLOCO_WITH_MPI "Distribute sweeps over MPI ranks when MPI is found" ON)
if(MODLOCO_WITH_MPI)
  # MPI's C API, reached through its CXX component (without the deprecated C++ bindings) so that a project
  # using the installed package needs no C compiler: cmake/modlocoConfig.cmake.in asks for the same
  set(MPI_CXX_SKIP_MPICXX TRUE)
  find_package(MPI COMPONENTS CXX)
endif()
if(MPI_CXX_FOUND)
  target_link_libraries(modloco PRIVATE MPI::MPI_CXX)
  target_compile_definitions(modloco PRIVATE MODLOCO_HAVE_MPI=1)
else()
  target_compile_definitions(modloco PRIVATE MODLOCO_HAVE_MPI=0)
  message(STATUS "modloco: MPI not found (Debian: libopenmpi-dev): sweeps use local worker processes only")
endif()

configure_file(cmake/version.hpp.in ${PROJECT_BINARY_DIR}/generated/modloco_version.hpp @ONLY)

# the command line: parses, calls the library, prints
file(GLOB MODLOCO_APP_SOURCES CONFIGURE_DEPENDS apps/modloco/*.cpp)
add_executable(modloco_cli ${MODLOCO_APP_SOURCES})
set_target_properties(modloco_cli PROPERTIES OUTPUT_NAME modloco)
target_link_libraries(modloco_cli PRIVATE modloco CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_options(modloco_cli PRIVATE -Wall -Wextra)
# the shipped presets are found relative to the binary (../share/modloco by default), so that an install under
# another prefix, or a package unpacked anywhere, finds its own
file(RELATIVE_PATH _modloco_data_from_bin ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/modloco)
target_compile_definitions(modloco_cli PRIVATE MODLOCO_DATA_FROM_BIN="${_modloco_data_from_bin}")

# the HTML replay viewer (viewer/): three.js from npm, bundled by esbuild into one page that is compiled into
# the binary. Packages are installed into the build tree, so build folders never share a node_modules.
option(MODLOCO_BUILD_VIEWER "Bundle the offline HTML replay viewer (needs node and npm)" ON)
set(MODLOCO_VIEWER OFF)
if(MODLOCO_BUILD_VIEWER)
  find_program(MODLOCO_NODE node)
  find_program(MODLOCO_NPM npm)
  if(MODLOCO_NODE AND MODLOCO_NPM)
    set(MODLOCO_VIEWER ON)
  else()
    message(WARNING "modloco: node or npm not found: the viewer is disabled ('modloco view' will say so)")
  endif()
endif()
if(MODLOCO_VIEWER)
  set(_vsrc ${PROJECT_SOURCE_DIR}/viewer)
  set(_vout ${PROJECT_BINARY_DIR}/viewer)
  file(GLOB _viewer_sources CONFIGURE_DEPENDS ${_vsrc}/src/*)
  # no WORKING_DIRECTORY: Makefile generators enter it before the first COMMAND could make it, so npm enters it
  # itself through `cmake -E chdir`
  add_custom_command(OUTPUT ${_vout}/node_modules/.modloco-installed
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_vout}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_vsrc}/package.json ${_vsrc}/package-lock.json ${_vout}
    COMMAND ${CMAKE_COMMAND} -E chdir ${_vout} ${MODLOCO_NPM} ci --no-audit --no-fund --loglevel=error
    COMMAND ${CMAKE_COMMAND} -E touch ${_vout}/node_modules/.modloco-installed
    DEPENDS ${_vsrc}/package.json ${_vsrc}/package-lock.json
    COMMENT "viewer: npm ci")
  add_custom_command(OUTPUT ${_vout}/viewer_assets.cpp ${_vout}/replay_template.html
    COMMAND ${MODLOCO_NODE} ${_vsrc}/build.mjs --node-modules ${_vout}/node_modules --out ${_vout}
    DEPENDS ${_vout}/node_modules/.modloco-installed ${_vsrc}/build.mjs ${_viewer_sources}
    COMMENT "viewer: bundling three.js and the replay page")
  # one target drives both commands and the command line depends on it: with Makefile generators a custom command
  # whose output two targets list may otherwise run twice at once
  add_custom_target(modloco_viewer DEPENDS ${_vout}/viewer_assets.cpp ${_vout}/replay_template.html)
  add_dependencies(modloco_cli modloco_viewer)
  target_sources(modloco_cli PRIVATE ${_vout}/viewer_assets.cpp)
  target_compile_definitions(modloco_cli PRIVATE MODLOCO_HAVE_VIEWER=1)
  message(STATUS "modloco: viewer enabled (node ${MODLOCO_NODE})")
else()
  target_compile_definitions(modloco_cli PRIVATE MODLOCO_HAVE_VIEWER=0)
endif()

install(TARGETS modloco modloco_cli EXPORT modlocoTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/modloco DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# the shipped groups, gaits and sweep presets, which commands take by name (docs/install.md)
install(DIRECTORY data/groups data/gaits data/sweeps DESTINATION ${CMAKE_INSTALL_DATADIR}/modloco)
install(EXPORT modlocoTargets NAMESPACE modloco:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/modloco)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/modlocoConfig.cmake.in ${PROJECT_BINARY_DIR}/modlocoConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/modloco)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/modlocoConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/modlocoConfig.cmake ${PROJECT_BINARY_DIR}/modlocoConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/modloco)

# a Debian package of the install (`cpack -G DEB` in the build folder; docs/install.md): its dependencies are the
# shared libraries the binary links, found by dpkg-shlibdeps (dpkg-dev)
set(CPACK_PACKAGE_NAME modloco)
set(CPACK_PACKAGE_CONTACT "modloco developers <modloco@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "self-assembling modular robots and the self-organisation of their locomotion")
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "gnuplot-nox")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
include(CPack)

if(MODLOCO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# the Python module `modloco` (python/, docs/python.md): on by default when pybind11 and numpy are found for a
# Python 3 interpreter. Off under the sanitizers: an ASan-built extension loads only into an interpreter started with
# the ASan runtime preloaded (LD_PRELOAD), which the suite does not do.
include(cmake/python.cmake)
if(MODLOCO_BUILD_BENCH)
  add_subdirectory(bench)
endif()
# fuzz targets: libFuzzer programs with MODLOCO_FUZZ, otherwise replay programs that the test suite runs over
# data/fuzz/<target>/ (seed corpora and every input a fuzzer ever crashed on)
if(MODLOCO_FUZZ OR MODLOCO_BUILD_TESTS)
  add_subdirectory(fuzz)
endif()
