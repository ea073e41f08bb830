// hips-sim-calib: writes a simulated raw calibration recording plus the truth of its errors.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "tools/sim_calib/sim_calib.hpp"

namespace {

void usage(std::FILE* f) {
  std::fputs(
      "usage: hips-sim-calib SCENARIO -o RECORDING.csv [--truth TRUTH.toml] [--seed N]\n"
      "                      [--rate DEG_S] [--hold S] [--poses N] [--imu-hz HZ] [--mag-hz HZ]\n"
      "                      [--bad too-few|motion|no-span|one-plane]\n"
      "scenarios: six-position   >= 6 static orientations, --hold s each, handled in between\n"
      "                          (bad: too-few, motion, no-span)\n"
      "           turntable      each axis up, turning cw and ccw at --rate (bad: too-few)\n"
      "           mag-rotation   tumbled through many orientations (bad: one-plane)\n"
      "           walk           5 s still, 30 s walking, 5 s still\n",
      f);
}

bool number(const char* s, double* out) {
  char* end = nullptr;
  *out = std::strtod(s, &end);
  return end != s && *end == '\0';
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  const std::string scenario = argv[1];
  if (scenario == "-h" || scenario == "--help") {
    usage(stdout);
    return 0;
  }
  hips::simcal::Options opt;
  hips::simcal::Truth truth;
  std::string out, truth_path;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) {
      std::fprintf(stderr, "hips-sim-calib: %s needs a value\n", a.c_str());
      usage(stderr);
      return 2;
    }
    const char* v = argv[++i];
    double x = 0.0;
    const bool is_num = number(v, &x);
    if (a == "-o") {
      out = v;
    } else if (a == "--truth") {
      truth_path = v;
    } else if (a == "--bad") {
      opt.bad = v;
    } else if (a == "--seed" && is_num && x >= 0) {
      opt.seed = static_cast<uint64_t>(x);
    } else if (a == "--rate" && is_num) {
      opt.rate_deg_s = x;
    } else if (a == "--hold" && is_num) {
      opt.hold_s = x;
    } else if (a == "--poses" && is_num && x >= 1 && x <= 14) {
      opt.poses = static_cast<int>(x);
    } else if (a == "--imu-hz" && is_num) {
      opt.imu_rate_hz = x;
    } else if (a == "--mag-hz" && is_num) {
      opt.mag_rate_hz = x;
    } else {
      std::fprintf(stderr, "hips-sim-calib: bad option %s %s\n", a.c_str(), v);
      usage(stderr);
      return 2;
    }
  }
  if (out.empty()) {
    std::fputs("hips-sim-calib: -o RECORDING is required\n", stderr);
    usage(stderr);
    return 2;
  }
  std::string err;
  if (!hips::simcal::write_recording(scenario, truth, opt, out, &err)) {
    std::fprintf(stderr, "hips-sim-calib: %s\n", err.c_str());
    return 1;
  }
  if (!truth_path.empty() && !hips::simcal::write_truth(truth_path, truth, scenario, opt, &err)) {
    std::fprintf(stderr, "hips-sim-calib: %s\n", err.c_str());
    return 1;
  }
  return 0;
}
