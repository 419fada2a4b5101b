# An out-of-tree cavern plugin: builds against an installed cavern SDK.
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<cavern install prefix>
#   cmake --build build
#   CAVERN_PLUGIN_PATH=$PWD/build cavern plugins
cmake_minimum_required(VERSION 3.25)
project(speed_limit_filter LANGUAGES CXX)
find_package(cavern 0.1 REQUIRED)
cavern_add_plugin(NAME speed_limit SOURCES speed_limit.cpp)
