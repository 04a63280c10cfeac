# A separate project that uses the installed tcpfinger package (tests/CMakeLists.txt runs it).
cmake_minimum_required(VERSION 3.25)
project(tcpfinger_consumer LANGUAGES CXX)
find_package(tcpfinger REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE tcpfinger::core tcpfinger::viz)
