# cpp_loop -- a C++17 client of the installed fxt-nn controller package (fxtsym export-c + cmake --install).
#
#   cmake -S codegen/examples/cpp_loop -B build-client -DCMAKE_PREFIX_PATH=/opt/fxtsym
#   cmake --build build-client && build-client/cpp_loop --help
#
# -DFXTSYM_FXT_NN_USE_SHARED=ON links libfxtsym_fxt_nn.so instead of the static archive: the package's
# config file reads the option when find_package runs, so it is a cache variable of this project.
cmake_minimum_required(VERSION 3.14...3.31)
project(cpp_loop LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type (default Release)" FORCE)
endif()

option(FXTSYM_FXT_NN_USE_SHARED "Link the shared controller library" OFF)
find_package(fxtsym_fxt_nn REQUIRED)

add_executable(cpp_loop main.cpp)
set_target_properties(cpp_loop PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  # no -ffast-math anywhere near the loop: the library's status checks and the RMSE need IEEE semantics
  target_compile_options(cpp_loop PRIVATE -Wall -Wextra -pedantic)
endif()
target_link_libraries(cpp_loop PRIVATE fxtsym::fxt_nn)
