// Picks the transport of a reader from its configuration: hidapi for "hid", termios otherwise.
#pragma once

#include <memory>
#include <string>

#include "hal/byte_stream.hpp"

namespace hips::hal {

/// device: a tty path (/dev/ttyUSB0, /dev/serial/by-id/..., /dev/rfcomm0) for serial protocols;
/// "/dev/hidrawN" or "VVVV:PPPP" (hex vid:pid) for protocol "hid". The stream is not opened
/// (the reader opens it). nullptr with `error` naming the bad field otherwise.
std::unique_ptr<ByteStream> make_reader_stream(const std::string& protocol,
                                               const std::string& device, int baud,
                                               std::string& error);

}  // namespace hips::hal
