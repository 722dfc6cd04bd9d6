cmake_minimum_required(VERSION 3.22)
project(demcal VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# demcal is built where it runs (scripts/setup.sh), so the build machine's instruction set is safe to use;
# turn it off for binaries that are copied to other machines.
option(DEMCAL_NATIVE "optimise for the build machine's CPU (-march=native)" ON)
if(DEMCAL_NATIVE)
  add_compile_options(-march=native)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GSL REQUIRED)
find_package(NLopt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(doctest REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(SQLite3 REQUIRED)
# The C API only (the C++ bindings are deprecated); linked by the mpi module and the CLI, not by the tests.
enable_language(C)  # FindMPI probes the C API with the C compiler
find_package(MPI REQUIRED COMPONENTS C)

add_compile_options(-Wall -Wextra -Wpedantic)

# -DDEMCAL_SANITIZE=address,undefined builds everything with those sanitizers (scripts/sanitize.sh
# builds so in build-sanitize/ and runs the whole test suite).
set(DEMCAL_SANITIZE "" CACHE STRING "comma-separated -fsanitize= list (e.g. address,undefined); empty: none")
if(DEMCAL_SANITIZE)
  add_compile_options(-fsanitize=${DEMCAL_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${DEMCAL_SANITIZE})
endif()

# Most sources include nlohmann/json, Eigen and fmt, whose parsing is ~5 s of every compile; each
# target precompiles them once (CI builds from scratch on two cores).
option(DEMCAL_PCH "precompile the common third-party headers" ON)
set(demcal_pch_headers <nlohmann/json.hpp> <Eigen/Dense> <fmt/format.h> <algorithm> <cmath> <filesystem>
                       <functional> <map> <string> <vector>)
function(demcal_precompile target)
  if(DEMCAL_PCH)
    target_precompile_headers(${target} PRIVATE ${demcal_pch_headers})
  endif()
endfunction()

# One library per module; the DEPS list is the layering of DESIGN.md
# (core <- dem <- lab; core <- stats <- doe; calib uses both; io and cli on top).
function(demcal_module name)
  cmake_parse_arguments(M "" "" "DEPS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  if(sources)
    add_library(demcal_${name} STATIC ${sources})
    demcal_precompile(demcal_${name})
    target_include_directories(demcal_${name} PUBLIC ${PROJECT_SOURCE_DIR}/include)
    target_link_libraries(demcal_${name} PUBLIC ${M_DEPS})
  else()
    add_library(demcal_${name} INTERFACE)
    target_include_directories(demcal_${name} INTERFACE ${PROJECT_SOURCE_DIR}/include)
    target_link_libraries(demcal_${name} INTERFACE ${M_DEPS})
  endif()
endfunction()

configure_file(include/demcal/core/version.hpp.in
               ${PROJECT_BINARY_DIR}/generated/demcal/core/version.hpp @ONLY)

# The git description of the sources, part of core::build_id() and so of every run-store key.
set(DEMCAL_GIT_DESCRIPTION_FILE ${PROJECT_BINARY_DIR}/generated/demcal/core/git_description.inc)
add_custom_target(demcal_git_description
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${DEMCAL_GIT_DESCRIPTION_FILE}
          -P ${PROJECT_SOURCE_DIR}/cmake/write_build_id.cmake
  BYPRODUCTS ${DEMCAL_GIT_DESCRIPTION_FILE}
  COMMENT "git description for core::build_id()")

demcal_module(core  DEPS Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json)
target_include_directories(demcal_core PUBLIC ${PROJECT_BINARY_DIR}/generated)
add_dependencies(demcal_core demcal_git_description)
demcal_module(dem   DEPS demcal_core OpenMP::OpenMP_CXX)
# The kernel never reads errno: without this every std::sqrt carries a compare and a branch to a
# libm call that would set it, in the hottest loop. Values are unchanged (IEEE sqrt either way).
target_compile_options(demcal_dem PRIVATE -fno-math-errno)
demcal_module(lab   DEPS demcal_dem)
demcal_module(stats DEPS demcal_core GSL::gsl NLopt::nlopt)
demcal_module(doe   DEPS demcal_stats)
demcal_module(calib DEPS demcal_doe demcal_lab NLopt::nlopt SQLite::SQLite3)
demcal_module(io    DEPS demcal_calib)
demcal_module(mpi   DEPS demcal_calib MPI::MPI_C)  # campaign runs over MPI ranks, for the CLI only
# mpi.h pulls in the deprecated C++ bindings when compiled as C++ unless told not to.
target_compile_definitions(demcal_mpi PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)

file(GLOB cli_sources CONFIGURE_DEPENDS src/cli/*.cpp)
add_executable(demcal ${cli_sources})
target_link_libraries(demcal PRIVATE demcal_io demcal_mpi CLI11::CLI11)
demcal_precompile(demcal)
target_compile_definitions(demcal PRIVATE DEMCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# A developer working on one module can build only its tests:
#   -DDEMCAL_TEST_GLOB="tests/main.cpp;tests/test_doe*.cpp" -DDEMCAL_TEST_LIBS=demcal_doe
set(DEMCAL_TEST_GLOB "tests/*.cpp" CACHE STRING "test sources (globs, relative to the source dir)")
set(DEMCAL_TEST_LIBS "demcal_io" CACHE STRING "libraries the test executable links")
enable_testing()
file(GLOB test_sources CONFIGURE_DEPENDS ${DEMCAL_TEST_GLOB})
add_executable(demcal_tests ${test_sources})
target_link_libraries(demcal_tests PRIVATE ${DEMCAL_TEST_LIBS} doctest::doctest)
demcal_precompile(demcal_tests)
target_compile_definitions(demcal_tests PRIVATE
  DEMCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DEMCAL_CLI="$<TARGET_FILE:demcal>"
  # The CLI tests start `demcal calibrate` under MPI with these (FindMPI's launcher and its -np flag).
  DEMCAL_MPIEXEC="${MPIEXEC_EXECUTABLE}"
  DEMCAL_MPIEXEC_NUMPROC_FLAG="${MPIEXEC_NUMPROC_FLAG}")
if(DEMCAL_TEST_GLOB STREQUAL "tests/*.cpp")
  add_dependencies(demcal_tests demcal)  # the CLI tests run the built executable
endif()
include(doctest)
doctest_discover_tests(demcal_tests)

# The JSON Schemas of the input formats (docs/schemas/) against every bundled example, and broken
# copies of the examples against the schemas. scripts/setup.sh installs Debian's python3-jsonschema,
# which only /usr/bin/python3 sees, so that interpreter is preferred to another python3 on PATH.
find_program(DEMCAL_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(DEMCAL_PYTHON3 NAMES python3)
if(DEMCAL_PYTHON3)
  add_test(NAME "json schemas: every bundled example validates, and broken ones are refused"
           COMMAND ${DEMCAL_PYTHON3} ${PROJECT_SOURCE_DIR}/tests/schemas/check_schemas.py ${PROJECT_SOURCE_DIR})
  # Every documented demcal command line parses (DEMCAL_PARSE_ONLY: nothing is run).
  add_test(NAME "docs: every demcal command in the README and docs parses"
           COMMAND ${DEMCAL_PYTHON3} ${PROJECT_SOURCE_DIR}/tests/docs/check_doc_commands.py ${PROJECT_SOURCE_DIR} $<TARGET_FILE:demcal>)
else()
  message(WARNING "python3 not found: the JSON schema test (tests/schemas/check_schemas.py) is not registered")
endif()

file(GLOB bench_sources CONFIGURE_DEPENDS bench/*.cpp)
if(bench_sources)
  add_executable(demcal_bench ${bench_sources})
  target_link_libraries(demcal_bench PRIVATE demcal_io)
  add_custom_target(bench COMMAND demcal_bench DEPENDS demcal_bench USES_TERMINAL)
endif()
