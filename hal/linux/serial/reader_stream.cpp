#include "hal/linux/serial/reader_stream.hpp"

#include <cstdlib>

#include "hal/linux/serial/termios_stream.hpp"
#if HIPS_HAVE_HIDAPI
#include "hal/linux/serial/hidapi_stream.hpp"
#endif

namespace hips::hal {
namespace {

bool parse_hex16(const std::string& s, uint16_t& out) {
  if (s.empty() || s.size() > 4) return false;
  char* end = nullptr;
  const unsigned long v = std::strtoul(s.c_str(), &end, 16);
  if (end == nullptr || *end != '\0') return false;
  out = static_cast<uint16_t>(v);
  return true;
}

}  // namespace

std::unique_ptr<ByteStream> make_reader_stream(const std::string& protocol,
                                               const std::string& device, int baud,
                                               std::string& error) {
  if (device.empty()) {
    error = "rfid.device: empty";
    return nullptr;
  }
  if (protocol == "hid") {
#if HIPS_HAVE_HIDAPI
    HidSettings hs;
    if (device.rfind("/dev/", 0) == 0) {
      hs.path = device;
    } else {
      const std::size_t colon = device.find(':');
      if (colon == std::string::npos || !parse_hex16(device.substr(0, colon), hs.vid) ||
          !parse_hex16(device.substr(colon + 1), hs.pid)) {
        error = "rfid.device: '" + device + "' is neither /dev/hidrawN nor VVVV:PPPP (hex)";
        return nullptr;
      }
    }
    return std::make_unique<HidapiStream>(hs);
#else
    error = "rfid.protocol: hid needs hidapi, which this build was configured without";
    return nullptr;
#endif
  }
  if (!TermiosStream::baud_supported(baud)) {
    error = "rfid.baud: " + std::to_string(baud) + " is not a standard rate";
    return nullptr;
  }
  SerialSettings ss;
  ss.path = device;
  ss.baud = baud;
  return std::make_unique<TermiosStream>(ss);
}

}  // namespace hips::hal
