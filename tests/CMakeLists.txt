# The whole test suite, run by `make test` (ctest).  Three kinds:
#   unit/      GoogleTest on the engine-free core, one CTest entry per test case
#   styles/    pytest files that run small decks through build/liggghts-soilbag
#              under mpirun at 1 and 2 ranks; each file is one CTest entry
#   postproc/  pytest on the Python package
find_package(GTest QUIET)
if(NOT GTest_FOUND)
  message(FATAL_ERROR "GoogleTest not found. Install the Debian package: apt-get install libgtest-dev")
endif()
include(GoogleTest)

file(GLOB UNIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(unit_tests ${UNIT_TEST_SOURCES})
target_link_libraries(unit_tests PRIVATE soilbag_core GTest::gtest_main)
target_compile_options(unit_tests PRIVATE ${SOILBAG_WARNINGS})
gtest_discover_tests(unit_tests TEST_PREFIX "unit/" PROPERTIES LABELS unit)

# The LAMMPS driver when CMake built it (else empty: the tests' LAMMPS cases skip).
if(SOILBAG_HAVE_LAMMPS)
  set(SOILBAG_LMP_DRIVER_PATH "$<TARGET_FILE:lmp-soilbag>")
else()
  set(SOILBAG_LMP_DRIVER_PATH "")
endif()
set(SOILBAG_TEST_ENV
    "SOILBAG_DRIVER=$<TARGET_FILE:liggghts-soilbag>"
    "SOILBAG_LMP_DRIVER=${SOILBAG_LMP_DRIVER_PATH}"
    "SOILBAG_ROOT=${CMAKE_SOURCE_DIR}"
    "SOILBAG_MPIRUN=${CMAKE_SOURCE_DIR}/scripts/soilbag-mpirun"
    "PYTHONPATH=${CMAKE_SOURCE_DIR}/postproc:${CMAKE_SOURCE_DIR}/tests"
    "PYTHONDONTWRITEBYTECODE=1"
    "MPLBACKEND=Agg")

# pytest files: PROCESSORS tells `ctest -j` how many cores a file's runs occupy
# (the style tests run decks at 2 ranks), so parallel ctest never oversubscribes.
function(soilbag_add_pytests kind processors)
  file(GLOB files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/test_*.py)
  foreach(file IN LISTS files)
    get_filename_component(name ${file} NAME_WE)
    add_test(NAME ${kind}/${name}
             COMMAND ${SOILBAG_PYTHON} -m pytest -q -ra -p no:cacheprovider ${file}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(${kind}/${name} PROPERTIES ENVIRONMENT "${SOILBAG_TEST_ENV}"
                         PROCESSORS ${processors} LABELS ${kind} TIMEOUT 900)
  endforeach()
endfunction()

soilbag_add_pytests(styles 2)
# style tests whose runs are all at 1 rank (one core each)
foreach(name test_cyclic_resume test_stability_resume)
  set_tests_properties(styles/${name} PROPERTIES PROCESSORS 1)
endforeach()
soilbag_add_pytests(postproc 1)
