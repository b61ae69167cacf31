find_package(GTest REQUIRED)
include(GoogleTest)
# one test binary; every *_test.cpp below tests/ (mirroring src/)
file(GLOB_RECURSE MODLOCO_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(modloco_tests ${MODLOCO_TEST_SOURCES})
target_link_libraries(modloco_tests PRIVATE modloco GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
target_include_directories(modloco_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(modloco_tests PRIVATE
  MODLOCO_SOURCE_DIR="${PROJECT_SOURCE_DIR}" MODLOCO_CLI="$<TARGET_FILE:modloco_cli>")
add_dependencies(modloco_tests modloco_cli)
gtest_discover_tests(modloco_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# the replay page in headless Chromium (needs the viewer; exit 77 = skipped when Chromium is missing)
if(MODLOCO_VIEWER)
  find_program(MODLOCO_CHROMIUM NAMES chromium chromium-browser)
  add_test(NAME viewer.browser
    COMMAND ${MODLOCO_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/viewer/browser_test.mjs --cli $<TARGET_FILE:modloco_cli>
            --chromium "$<$<BOOL:${MODLOCO_CHROMIUM}>:${MODLOCO_CHROMIUM}>" --work ${CMAKE_CURRENT_BINARY_DIR}/viewer_browser)
  set_tests_properties(viewer.browser PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
endif()

# the installed tree: shipped presets by name, from an empty folder (docs/install.md)
add_test(NAME install.presets
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/installed_tree_test.sh ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/install_tree)
set_tests_properties(install.presets PROPERTIES TIMEOUT 300)

# (not in the sanitizer builds: their static library needs the sanitizer runtime that a plain consumer does not link)
if(NOT MODLOCO_SANITIZE AND NOT MODLOCO_FUZZ)
# the installed package used from a project declared with LANGUAGES CXX only (docs/library.md): install into a
# prefix under the build tree, then configure, build and run tests/package/consumer against it
add_test(NAME package.find_package_cxx_only
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package_consumer
          -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/package/consumer "-DGENERATOR=${CMAKE_GENERATOR}" -DCONFIG=$<CONFIG>
          -P ${CMAKE_CURRENT_SOURCE_DIR}/package/install_and_consume.cmake)
set_tests_properties(package.find_package_cxx_only PROPERTIES TIMEOUT 300)
endif()
