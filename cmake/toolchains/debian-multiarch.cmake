# The part of the Debian multiarch cross toolchains that both targets share: the caller sets
# CMAKE_SYSTEM_PROCESSOR, HIPS_CROSS_TRIPLE and HIPS_QEMU_NAME, then includes this file.
set(CMAKE_SYSTEM_NAME Linux)

set(CMAKE_C_COMPILER ${HIPS_CROSS_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${HIPS_CROSS_TRIPLE}-g++)

# Multiarch: target libraries live in /usr/lib/<triple>, headers of arch-independent packages
# (Eigen, toml++) in /usr/include, which both architectures share.
set(CMAKE_FIND_ROOT_PATH /usr/${HIPS_CROSS_TRIPLE} /usr/lib/${HIPS_CROSS_TRIPLE})
set(CMAKE_LIBRARY_ARCHITECTURE ${HIPS_CROSS_TRIPLE})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)

# pkg-config must report the target's .pc files, not the build machine's.
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/${HIPS_CROSS_TRIPLE}/pkgconfig:/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")

find_program(HIPS_QEMU ${HIPS_QEMU_NAME} ${HIPS_QEMU_NAME}-static)
# The tests run on the multiarch runtime (libc6:<arch>, the libraries they were linked with, its
# loader in /lib). Pointing qemu at the cross compiler's own libc (-L /usr/<triple>, an older
# build of glibc) mixes two glibcs, and a guest thread then never starts: only where the multiarch
# libc is absent is that prefix used.
if(HIPS_QEMU AND EXISTS /usr/lib/${HIPS_CROSS_TRIPLE}/libc.so.6)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${HIPS_QEMU})
elseif(HIPS_QEMU)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${HIPS_QEMU} -L /usr/${HIPS_CROSS_TRIPLE})
endif()
