# A robot-side program that uses only formsim's formation library:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<formsim install prefix>
cmake_minimum_required(VERSION 3.16)
project(formation_only LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(formsim 0.1 REQUIRED)
add_executable(formation_only main.cpp)
target_link_libraries(formation_only PRIVATE formsim::formation)
