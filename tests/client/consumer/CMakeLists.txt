# An outside project using the installed client package: only find_package, no source tree.
cmake_minimum_required(VERSION 3.25)
project(terrain_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(terrain_client 0.1 CONFIG REQUIRED)

add_executable(terrain_consumer main.cpp)
target_link_libraries(terrain_consumer PRIVATE terrain::client)
