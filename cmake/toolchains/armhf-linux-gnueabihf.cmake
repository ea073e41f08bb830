# Cross build for 32-bit ARM Linux, hard float (Raspberry Pi OS 32-bit, BeagleBone, i.MX6) with Debian's
# g++-arm-linux-gnueabihf and the :armhf -dev packages installed through multiarch
# (tools/cross-build.sh armhf sets all of that up).
# ctest runs the test binaries through qemu-user (CMAKE_CROSSCOMPILING_EMULATOR).
set(CMAKE_SYSTEM_PROCESSOR arm)
set(HIPS_CROSS_TRIPLE arm-linux-gnueabihf)
set(HIPS_QEMU_NAME qemu-arm)
include(${CMAKE_CURRENT_LIST_DIR}/debian-multiarch.cmake)
