# The outside consumer of the installed client (tests/install_consumer/main.cc).
cmake_minimum_required(VERSION 3.20)
project(rtfgo_consumer CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(rtfgo 0.1 REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE rtfgo::client rtfgo::io)
