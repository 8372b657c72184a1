# Every dependency comes from Debian 12's apt (see scripts/install-deps.sh).
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# Debian's OpenVDB 10 ships its Find module outside CMake's default path.
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenMP REQUIRED)
find_package(Threads REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(fmt REQUIRED)
find_package(Catch2 REQUIRED)

# Image files: OpenEXR and libpng directly (the `pyre` binary does not link OpenImageIO,
# whose dependencies cost hundreds of shared libraries at start-up).
find_package(OpenEXR CONFIG REQUIRED)
find_package(PNG REQUIRED)

# OpenImageIO, only for the tests (an independent reader and writer): its CMake config
# names /usr/include/opencv4 and OpenColorIO 2.1's is broken on Debian 12: pkg-config
# works for both.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OpenImageIO REQUIRED IMPORTED_TARGET OpenImageIO)
pkg_check_modules(OpenColorIO REQUIRED IMPORTED_TARGET OpenColorIO)
# FreeType: the labels of the validation's error plot (DejaVu Sans, fonts-dejavu-core).
pkg_check_modules(FreeType REQUIRED IMPORTED_TARGET freetype2)
# zlib and blosc: the compressed chunks of VDB files, for pyre's own decoder.
find_package(ZLIB REQUIRED)
pkg_check_modules(Blosc REQUIRED IMPORTED_TARGET blosc)
