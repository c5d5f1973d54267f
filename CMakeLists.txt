# smcvel_pin._native: the closed loop of simulate() in C++ (cpp/), a nanobind extension
# compiled against the header-only part of Pinocchio 4.1.0 as shipped in the libpinocchio
# wheel (a dependency of pin), Eigen from cmeel-eigen and Boost headers from cmeel-boost.
#
# The project starts with LANGUAGES NONE: without a working C++ compiler the install still
# succeeds with the pure-Python package (smcvel_pin.sim.native.available() is then False
# and simulate() runs its Python loop).
cmake_minimum_required(VERSION 3.18...3.31)
project(smcvel_pin LANGUAGES NONE)

option(SMCVEL_NATIVE "Build the native closed loop smcvel_pin._native (needs a C++17 compiler)" ON)
set(SMCVEL_OPT_LEVEL "3" CACHE STRING "Optimisation level of the native module: 2 or 3")
set(SMCVEL_PINOCCHIO_VERSION "4.1.0" CACHE STRING
    "Pinocchio version the headers must have (must equal pin== in pyproject.toml)")

function(smcvel_native_off reason)
  message(WARNING "smcvel-pin: the native closed loop is OFF (${reason}); installing the "
                  "pure-Python package only (simulate() runs its Python loop).")
endfunction()

if(NOT SMCVEL_NATIVE)
  smcvel_native_off("SMCVEL_NATIVE=OFF")
  return()
endif()

include(CheckLanguage)
# check_language caches a NOTFOUND result: in a persistent build dir a compiler installed
# later would never be noticed. Look again on every configure.
if(DEFINED CACHE{CMAKE_CXX_COMPILER} AND NOT CMAKE_CXX_COMPILER)
  unset(CMAKE_CXX_COMPILER CACHE)
endif()
check_language(CXX)
if(NOT CMAKE_CXX_COMPILER)
  smcvel_native_off("no working C++ compiler found")
  return()
endif()
enable_language(CXX)

# ---- flags ------------------------------------------------------------------------------
# No -ffast-math/-Ofast (the native loop must give the Python path's numbers bit for bit and
# keep NaN semantics) and no -march=native (CI machines differ; FMA would change results).
foreach(flags IN ITEMS CMAKE_CXX_FLAGS CMAKE_CXX_FLAGS_RELEASE CMAKE_CXX_FLAGS_RELWITHDEBINFO)
  if("${${flags}}" MATCHES "(-ffast-math|-Ofast|-march=native|-mtune=native|-mfma)")
    message(FATAL_ERROR "${flags} contains '${CMAKE_MATCH_1}', which this module must not use")
  endif()
endforeach()
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

# ---- Python and nanobind ----------------------------------------------------------------
# SKBUILD_SABI_COMPONENT is Development.SABIModule when scikit-build-core builds an abi3
# wheel (wheel.py-api = "cp312" on Python >= 3.12), else empty.
find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module
             ${SKBUILD_SABI_COMPONENT})

# A persistent build dir outlives pip's isolated build environments, whose paths change on
# every run: never trust a cached location of a build requirement.
unset(nanobind_DIR CACHE)
unset(Eigen3_DIR CACHE)
unset(Boost_DIR CACHE)
unset(boost_headers_DIR CACHE)

execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_VARIABLE SMCVEL_NANOBIND_CMAKE_DIR OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE _nb_rc)
if(NOT _nb_rc EQUAL 0)
  message(FATAL_ERROR "nanobind is not importable by ${Python_EXECUTABLE} (a build requirement)")
endif()
find_package(nanobind CONFIG REQUIRED HINTS "${SMCVEL_NANOBIND_CMAKE_DIR}" NO_DEFAULT_PATH)

# ---- cmeel prefixes: Pinocchio, Eigen, Boost --------------------------------------------
execute_process(
  COMMAND "${Python_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/cmake/cmeel_prefixes.py"
  OUTPUT_VARIABLE SMCVEL_CMEEL_PREFIXES OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE _cmeel_rc)
if(NOT _cmeel_rc EQUAL 0 OR SMCVEL_CMEEL_PREFIXES STREQUAL "")
  message(FATAL_ERROR "no cmeel.prefix found next to ${Python_EXECUTABLE}: "
                      "pin==${SMCVEL_PINOCCHIO_VERSION} and cmeel-eigen are build requirements")
endif()
message(STATUS "cmeel prefixes: ${SMCVEL_CMEEL_PREFIXES}")

# Pinocchio headers: the libpinocchio wheel's <prefix>/include/pinocchio. Its own
# pinocchioConfig.cmake is not used: it find_dependency()s urdfdom_headers, urdfdom, coal,
# OpenMP and Boost components, and fails on the missing urdfdom_headers config of the
# cmeel-urdfdom wheel.
set(SMCVEL_PINOCCHIO_INCLUDE_DIR "")
foreach(prefix IN LISTS SMCVEL_CMEEL_PREFIXES)
  if(EXISTS "${prefix}/include/pinocchio/config.hpp")
    set(SMCVEL_PINOCCHIO_INCLUDE_DIR "${prefix}/include")
    break()
  endif()
endforeach()
if(NOT SMCVEL_PINOCCHIO_INCLUDE_DIR)
  message(FATAL_ERROR "pinocchio/config.hpp not found under ${SMCVEL_CMEEL_PREFIXES}")
endif()
file(STRINGS "${SMCVEL_PINOCCHIO_INCLUDE_DIR}/pinocchio/config.hpp" _pin_version_line
     REGEX "define[ \t]+PINOCCHIO_VERSION[ \t]+\"")
string(REGEX REPLACE ".*\"([^\"]+)\".*" "\\1" SMCVEL_FOUND_PINOCCHIO "${_pin_version_line}")
if(NOT SMCVEL_FOUND_PINOCCHIO VERSION_EQUAL SMCVEL_PINOCCHIO_VERSION)
  message(FATAL_ERROR "Pinocchio headers are ${SMCVEL_FOUND_PINOCCHIO} (${SMCVEL_PINOCCHIO_INCLUDE_DIR}), "
                      "expected ${SMCVEL_PINOCCHIO_VERSION}")
endif()

list(PREPEND CMAKE_PREFIX_PATH ${SMCVEL_CMEEL_PREFIXES})
find_package(Eigen3 3.4 CONFIG REQUIRED)                    # cmeel-eigen: share/eigen3/cmake
find_package(Boost 1.80 CONFIG REQUIRED COMPONENTS headers) # cmeel-boost: lib/cmake/Boost-*
message(STATUS "Pinocchio ${SMCVEL_FOUND_PINOCCHIO}: ${SMCVEL_PINOCCHIO_INCLUDE_DIR}")
message(STATUS "Eigen ${Eigen3_VERSION}: ${Eigen3_DIR}")
message(STATUS "Boost ${Boost_VERSION}: ${Boost_DIR}")

# ---- the module -------------------------------------------------------------------------
# aba.cpp, rnea.cpp (rnea, gravity) and model.cpp (the model and its Data) instantiate
# Pinocchio (1.5, 1 and 0.5 min, up to 3 GB each); the others are light. aba.cpp, the
# longest, is listed first, so that with two jobs the others compile beside it. NOMINSIZE: nanobind would add -Os in Release, after
# -O3. NB_STATIC (the default) links nanobind's own small library statically. STABLE_ABI:
# on Python >= 3.12 with Python::SABIModule (an abi3 wheel build) the module uses the
# limited API only (_native.abi3.so, one wheel for 3.12+); elsewhere nanobind ignores it.
nanobind_add_module(_native NOMINSIZE NB_STATIC STABLE_ABI
  cpp/aba.cpp
  cpp/rnea.cpp
  cpp/model.cpp
  cpp/plant.cpp
  cpp/sensor.cpp
  cpp/controllers.cpp
  cpp/closed_loop.cpp
  cpp/bindings.cpp)
target_include_directories(_native SYSTEM PRIVATE "${SMCVEL_PINOCCHIO_INCLUDE_DIR}")
target_link_libraries(_native PRIVATE Eigen3::Eigen Boost::headers)
# The macros of Pinocchio's pinocchio::pinocchio_headers target (see
# lib/cmake/pinocchio/pinocchioTargets.cmake). PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION is
# deliberately absent: everything is instantiated here, header-only.
target_compile_definitions(_native PRIVATE
  BOOST_MPL_LIMIT_LIST_SIZE=30
  BOOST_MPL_LIMIT_VECTOR_SIZE=30
  BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS
  BOOST_FUSION_INVOKE_MAX_ARITY=12)
if(NOT SMCVEL_OPT_LEVEL MATCHES "^[23]$")
  message(FATAL_ERROR "SMCVEL_OPT_LEVEL must be 2 or 3")
endif()
# -O<n> after CMake's Release -O3 wins. -ffp-contract=off: no fused multiply-add, so that
# every a + b*c rounds twice, as in Python.
target_compile_options(_native PRIVATE
  $<$<NOT:$<CONFIG:Debug>>:-O${SMCVEL_OPT_LEVEL}>
  -ffp-contract=off)
set_target_properties(_native PROPERTIES
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
string(TOUPPER "${CMAKE_BUILD_TYPE}" _bt)
target_compile_definitions(_native PRIVATE
  "SMCVEL_CXX_FLAGS=\"${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_bt}} -O${SMCVEL_OPT_LEVEL} -ffp-contract=off -fvisibility=hidden\"")

install(TARGETS _native LIBRARY DESTINATION smcvel_pin)
message(STATUS "smcvel-pin: native closed loop ON (-O${SMCVEL_OPT_LEVEL}, ${CMAKE_BUILD_TYPE})")
