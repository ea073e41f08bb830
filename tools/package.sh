#!/usr/bin/env bash
# The Debian package of the unit: tools/package.sh ARCH [OUT_DIR]
#   ARCH     amd64 (native build on an amd64 machine) | arm64 | armhf (cross builds through
#            tools/cross-build.sh: Debian's cross compiler and multiarch -dev packages)
#   OUT_DIR  where hips_<version>_<arch>.deb is written (default build/package/)
# Builds the `hips` target (Release, warnings as errors) and packs it with CPack's DEB generator
# (cmake/Packaging.cmake: binary, systemd unit, sysusers.d, tmpfiles.d, udev rules, conffile
# /etc/hips/hips.toml, documentation). Prints the path of the package on its last line.
# Environment: HIPS_PACKAGE_BUILD_DIR reuses a configured build folder (CI passes build/release);
#              default build/package-amd64, or build/cross-<arch> (shared with cross-build.sh).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
arch="${1:-}"
out="${2:-$here/build/package}"
case "$arch" in
  amd64|arm64|armhf) ;;
  *) echo "usage: $0 amd64|arm64|armhf [OUT_DIR]" >&2; exit 2 ;;
esac
mkdir -p "$out"
out="$(cd "$out" && pwd)"

if [ "$arch" = amd64 ]; then
  host="$(dpkg --print-architecture)"
  if [ "$host" != amd64 ]; then
    echo "package: amd64 is built natively; this machine is $host" >&2
    exit 2
  fi
  build="${HIPS_PACKAGE_BUILD_DIR:-$here/build/package-amd64}"
  if [ ! -f "$build/CMakeCache.txt" ]; then
    cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DHIPS_WERROR=ON \
      -DHIPS_BUILD_TESTS=OFF ${HIPS_PACKAGE_CMAKE_ARGS:-}
  fi
  cmake --build "$build" --target hips -j "${JOBS:-$(nproc)}"
else
  build="${HIPS_PACKAGE_BUILD_DIR:-$here/build/cross-$arch}"
  HIPS_CROSS_TARGETS=hips HIPS_CROSS_CTEST_ARGS=none "$here/tools/cross-build.sh" "$arch" "$build"
fi

# CPack's scratch folder stays in the build folder; only the .deb goes to OUT_DIR.
scratch="$build/cpack"
rm -rf "$scratch"
(cd "$build" && cpack -G DEB -B "$scratch" --config "$build/CPackConfig.cmake" > "$scratch.log") ||
  { cat "$scratch.log" >&2; exit 1; }
deb="$(ls "$scratch"/hips_*_"$arch".deb)"
mv -f "$deb" "$out/"
echo "$out/$(basename "$deb")"
