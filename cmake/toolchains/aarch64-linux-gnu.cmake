# Cross build for 64-bit ARM Linux (Raspberry Pi 3/4/5, CM4 with a 64-bit OS) with Debian's
# g++-aarch64-linux-gnu and the :arm64 -dev packages installed through multiarch
# (tools/cross-build.sh aarch64 sets all of that up).
# ctest runs the test binaries through qemu-user (CMAKE_CROSSCOMPILING_EMULATOR).
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(HIPS_CROSS_TRIPLE aarch64-linux-gnu)
set(HIPS_QEMU_NAME qemu-aarch64)
include(${CMAKE_CURRENT_LIST_DIR}/debian-multiarch.cmake)
