# The compiled core: one extension module, frames._core, built ahead of time by scikit-build-core
# when the package is installed (no JIT in a user's process).
cmake_minimum_required(VERSION 3.18...3.30)
project(framekin_core LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.10 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import numpy; print(numpy.get_include())"
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE NUMPY_INCLUDE COMMAND_ERROR_IS_FATAL ANY)

# Fixed floating-point semantics: IEEE operations in the written order, no fused multiply-add
# (which would make the SIMD and scalar paths, and the machines, disagree in the last bit).
set(FK_FLAGS -O3 -ffp-contract=off -fno-fast-math -fno-math-errno -fno-trapping-math)

# The batch kernels twice: baseline x86-64 (SSE2) and AVX2 (without FMA), picked at run time.
add_library(fk_kernels_base OBJECT core/kernels.cpp)
target_compile_definitions(fk_kernels_base PRIVATE FK_NS=base)
add_library(fk_kernels_avx2 OBJECT core/kernels.cpp)
target_compile_definitions(fk_kernels_avx2 PRIVATE FK_NS=avx2)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  target_compile_options(fk_kernels_avx2 PRIVATE -mavx2 -mno-fma)
  target_compile_definitions(fk_kernels_avx2 PRIVATE FK_HAVE_AVX2=1)
endif()
foreach(t fk_kernels_base fk_kernels_avx2)
  target_compile_options(${t} PRIVATE ${FK_FLAGS})
  set_target_properties(${t} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endforeach()

nanobind_add_module(_core NB_STATIC
  core/module.cpp core/latency.cpp core/lm.cpp core/tree.cpp core/collision.cpp
  $<TARGET_OBJECTS:fk_kernels_base> $<TARGET_OBJECTS:fk_kernels_avx2>)
target_compile_options(_core PRIVATE ${FK_FLAGS})
# numpy's C API for the latency paths: an array's pointer in a few nanoseconds (nanobind's
# ndarray conversion costs about 0.3 us an argument, a third of a one-configuration FK)
target_include_directories(_core PRIVATE ${NUMPY_INCLUDE})
find_package(Threads REQUIRED)
target_link_libraries(_core PRIVATE Threads::Threads)
install(TARGETS _core LIBRARY DESTINATION frames)
