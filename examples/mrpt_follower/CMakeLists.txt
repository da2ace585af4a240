# A follower steering a robot through MRPT's CRobot2NavInterface, outside
# the simulator: formsim::follower on MRPT's own differential-drive vehicle.
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<formsim install prefix>
cmake_minimum_required(VERSION 3.16)
project(mrpt_follower LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(formsim 0.1 REQUIRED)
add_executable(mrpt_follower main.cpp)
target_link_libraries(mrpt_follower PRIVATE formsim::follower)
