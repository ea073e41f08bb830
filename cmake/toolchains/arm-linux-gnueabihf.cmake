# Cross build for 32-bit ARM Linux, hard float (Raspberry Pi OS 32-bit, BeagleBone, i.MX6) with Debian's
# g++-arm-linux-gnueabihf and the :armhf -dev packages installed through multiarch
# (tools/cross-build.sh armhf sets all of that up; the file is named after the triple it uses).
# ctest runs the test binaries through qemu-user (CMAKE_CROSSCOMPILING_EMULATOR).
set(CMAKE_SYSTEM_PROCESSOR arm)
set(HIPS_CROSS_TRIPLE arm-linux-gnueabihf)
set(HIPS_QEMU_NAME qemu-arm)
# GCC notes that the ABI of passing some iterators changed in GCC 7.1 (-Wpsabi): information
# about builds mixing pre-7 objects, which a Debian 12 build never does; silenced.
set(CMAKE_CXX_FLAGS_INIT "-Wno-psabi")
include(${CMAKE_CURRENT_LIST_DIR}/debian-multiarch.cmake)
