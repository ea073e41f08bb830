# Install layout of the unit and its Debian package (CPack DEB; tools/package.sh builds it).
# Paths are Debian 12 / Raspberry Pi OS bookworm ones: the binary in /usr/bin (prefix /usr), the
# systemd unit and udev rules under /lib (merged-/usr systems see the same files under /usr/lib),
# sysusers.d and tmpfiles.d under /usr/lib, the configuration as a conffile in /etc/hips.
set(HIPS_SYSTEMD_UNIT_DIR "/lib/systemd/system" CACHE PATH "Folder of the systemd system units")
set(HIPS_UDEV_RULES_DIR "/lib/udev/rules.d" CACHE PATH "Folder of the udev rules")

set(_deploy ${PROJECT_SOURCE_DIR}/deploy)
install(FILES ${_deploy}/hips.service DESTINATION ${HIPS_SYSTEMD_UNIT_DIR})
install(FILES ${_deploy}/udev/60-hips.rules DESTINATION ${HIPS_UDEV_RULES_DIR})
install(FILES ${_deploy}/hips.sysusers DESTINATION lib/sysusers.d RENAME hips.conf)
install(FILES ${_deploy}/hips.tmpfiles DESTINATION lib/tmpfiles.d RENAME hips.conf)
install(FILES ${_deploy}/hips.modules-load DESTINATION lib/modules-load.d RENAME hips.conf)
install(FILES ${_deploy}/hips.toml.example DESTINATION /etc/hips RENAME hips.toml)
install(FILES README.md docs/device.md docs/configuration.md docs/outputs.md docs/faults.md
              docs/calibration.md deploy/hips.toml.example
        DESTINATION share/doc/hips)

# Debian architecture of the target (a cross build names its CPU in the toolchain file).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(_deb_arch amd64)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
  set(_deb_arch arm64)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^arm")
  set(_deb_arch armhf)
else()
  set(_deb_arch ${CMAKE_SYSTEM_PROCESSOR})
endif()
set(HIPS_DEB_ARCH ${_deb_arch} CACHE STRING "Debian architecture of the package")

# `cpack` installs what is built: tools/package.sh builds only `hips`, not every test first.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME hips)
set(CPACK_PACKAGE_VERSION ${HIPS_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_PACKAGE_CONTACT "HIPS maintainers <hips@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "indoor positioning unit for firefighters (IMU dead reckoning + RFID)")
set(CPACK_PACKAGE_DESCRIPTION
    "The waist-worn unit's firmware: `hips run` as a hardened systemd service (IMU on I2C or SPI, \
UHF RFID reader, pose stream and Cursor-on-Target to incident command), and the `hips` tools \
(replay, calibration, export).")
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME "hips_${HIPS_VERSION}_${HIPS_DEB_ARCH}.deb")
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${HIPS_DEB_ARCH})
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
# Runtime libraries of Debian 12 (the same names on Raspberry Pi OS bookworm); systemd >= 247 for
# ProtectProc= and sysusers' m lines.
set(_deb_depends "libc6 (>= 2.34), libstdc++6 (>= 12), libgcc-s1, systemd (>= 247)")
if(TARGET PkgConfig::GPIOD)
  string(APPEND _deb_depends ", libgpiod2 (>= 1.6)")
endif()
if(TARGET PkgConfig::HIDAPI)
  string(APPEND _deb_depends ", libhidapi-hidraw0 (>= 0.13)")
endif()
set(CPACK_DEBIAN_PACKAGE_DEPENDS "${_deb_depends}")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${_deploy}/debian/conffiles ${_deploy}/debian/postinst ${_deploy}/debian/prerm
    ${_deploy}/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
