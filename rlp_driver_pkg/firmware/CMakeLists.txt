# Board firmware core (portable C99), its unit tests and the Linux board emulator.
#   cmake -S . -B build && cmake --build build && ctest --test-dir build
cmake_minimum_required(VERSION 3.16)
project(rlp_firmware C)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-Wall -Wextra -Wpedantic -Werror=implicit-function-declaration)
endif()

add_library(rlp_core STATIC
  core/rlp_crc.c
  core/rlp_cobs.c
  core/rlp_protocol.c
  core/rlp_board.c)
target_include_directories(rlp_core PUBLIC core)
find_library(MATH_LIBRARY m)
if(MATH_LIBRARY)
  target_link_libraries(rlp_core PUBLIC ${MATH_LIBRARY})
endif()

add_executable(rlp_board_emulator emulator/rlp_board_emulator.c)
target_link_libraries(rlp_board_emulator PRIVATE rlp_core)

enable_testing()
foreach(name test_framing test_board)
  add_executable(${name} tests/${name}.c)
  target_link_libraries(${name} PRIVATE rlp_core)
  add_test(NAME ${name} COMMAND ${name})
endforeach()
add_executable(test_vectors tests/test_vectors.c)
target_link_libraries(test_vectors PRIVATE rlp_core)
add_test(NAME test_vectors COMMAND test_vectors ${CMAKE_CURRENT_SOURCE_DIR}/test_vectors.txt)
