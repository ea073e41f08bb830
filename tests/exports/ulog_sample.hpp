// The sample estimator run written by test_ulog and by the pyulog check (ulog_sample_writer).
#pragma once

#include <cmath>
#include <string>

#include "firmware/exports/ulog_writer.hpp"

namespace hips::test {

inline exports::EstimatorStateRow ulog_sample_row(int i) {
  exports::EstimatorStateRow r;
  r.t_us = 5'000'000 + static_cast<uint64_t>(i) * 10'000;
  const float a = 0.01f * static_cast<float>(i);
  r.q[0] = std::cos(0.5f * a);
  r.q[3] = std::sin(0.5f * a);
  r.gyro_bias[2] = 0.001f * static_cast<float>(i % 7);
  r.pos[0] = 0.05f * static_cast<float>(i);
  r.pos[1] = -0.02f * static_cast<float>(i);
  r.heading = a;
  r.att_var[0] = r.att_var[1] = 1e-4f;
  r.att_var[2] = 1e-3f + 1e-5f * static_cast<float>(i);
  r.pos_cov[0] = 0.01f * static_cast<float>(i);
  r.pos_cov[1] = 0.001f;
  r.pos_cov[2] = 0.02f * static_cast<float>(i);
  r.acc_gate = 0.5f;
  r.mag_gate = 1.5f;
  r.tag_gate = (i % 50 == 0) ? 0.25f : std::nanf("");
  r.step_len = 0.7f;
  r.steps = static_cast<uint32_t>(i / 60);
  r.activity = i < 100 ? 1 : 2;
  r.flags = static_cast<uint8_t>((i % 2) | ((i % 3 == 0) ? 2 : 0) | ((i % 50 == 0) ? 4 : 0));
  return r;
}

inline constexpr int kUlogSampleRows = 300;

/// Writes the sample run to `path`; returns false on any failure.
inline bool write_ulog_sample(const std::string& path, std::string& err) {
  exports::UlogWriter w;
  exports::UlogOptions opt;
  opt.ver_sw = "test-1234";
  opt.info.emplace_back("hips_recording", "walk_01.csv");
  opt.params.emplace_back("HIPS_STEP_K", 0.48f);
  if (!w.open(path, 5'000'000, opt, err)) return false;
  for (int i = 0; i < kUlogSampleRows; ++i) {
    if (w.write(ulog_sample_row(i)) != exports::UlogStatus::kOk) return false;
    if (i == 150 && w.log_text('6', ulog_sample_row(i).t_us, "tag E200 corrected") !=
                        exports::UlogStatus::kOk) {
      return false;
    }
  }
  return w.close();
}

}  // namespace hips::test
