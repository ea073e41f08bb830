#include "drivers/imu/sim/sim_imu_rig.hpp"

namespace hips::drivers::imu::sim {
namespace {
const hal::AddressPolicy& lsm_policy(hal::BusKind k) {
  return k == hal::BusKind::kSpi ? hal::address_policy::kLsm6dsoxSpi
                                 : hal::address_policy::kLsm6dsoxI2c;
}
const hal::AddressPolicy& lis_policy(hal::BusKind k) {
  return k == hal::BusKind::kSpi ? hal::address_policy::kLis3mdlSpi
                                 : hal::address_policy::kLis3mdlI2c;
}
}  // namespace

SimImuRig::SimImuRig(hal::BusKind kind, int64_t start_ns)
    : clock(start_ns),
      int1(&clock),
      mag_drdy(&clock),
      lsm_bus(lsm, kind, lsm_policy(kind)),
      lis_bus(lis, kind, lis_policy(kind)) {
  lsm.attach_int1(&int1);
  lsm.attach_clock(&clock);
  lis.attach_drdy(&mag_drdy);
  // Bus time as on the unit (I2C at 400 kHz, SPI at 10 MHz): reads are not instantaneous, so a
  // read-time stamp is later than the sample it reads, as on the device.
  const int64_t ns_per_byte = kind == hal::BusKind::kSpi ? 800 : 22'500;
  lsm_bus.set_wire_time(&clock, ns_per_byte);
  lis_bus.set_wire_time(&clock, ns_per_byte);
}

void SimImuRig::feed(const ImuSample& s) {
  const int64_t t_ns = s.t_us * 1000;
  if (clock.now_ns() < t_ns) clock.set_ns(t_ns);
  lsm.push_sample(t_ns, s.has_acc ? s.acc : Vec3::Zero(), s.has_gyr ? s.gyr : Vec3::Zero());
}

void SimImuRig::feed(const MagSample& s) {
  const int64_t t_ns = s.t_us * 1000;
  if (clock.now_ns() < t_ns) clock.set_ns(t_ns);
  lis.push_sample(s.mag, 25.0, t_ns);
}

}  // namespace hips::drivers::imu::sim
