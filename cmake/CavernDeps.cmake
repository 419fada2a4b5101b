# Every dependency is a Debian 12 package (ci/install-deps.sh). No downloads.
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 CONFIG REQUIRED)
find_package(nlohmann_json 3.10 CONFIG REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
# Bullet: the double-precision build. Plain find_package(Bullet) finds the float libraries.
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
find_package(fcl CONFIG REQUIRED)
find_package(assimp CONFIG REQUIRED)
find_package(octomap CONFIG REQUIRED)
find_package(nanoflann CONFIG REQUIRED)
