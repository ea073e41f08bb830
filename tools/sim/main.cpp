// hips-sim: writes a simulated walk (recording, checkpoints, truth, tag map) into a folder.
#include <sys/stat.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "tools/sim/sim.hpp"

namespace {

void usage(std::FILE* f) {
  std::fprintf(
      f,
      "usage: hips-sim <ring|office|steel|straight|work|uturn|walk-work> --seed N --out DIR\n"
      "                [--speed V] [--no-mag] [--duration-scale F]\n"
      "                [--tags all|all-but-one|corners|corridor]\n"
      "                [--start-walking] [--ideal] [--walker-k K] [--heel-strike G]\n"
      "                [--stand-upright] [--mount-error ROLL,PITCH,YAW_DEG]\n"
      "                [--turn drawn|pivot|arc] (uturn) [--gait-variety] [--gait-seed N]\n"
      "writes DIR/recording.csv, DIR/checkpoints.csv, DIR/truth.csv, DIR/steps.csv (and\n"
      "DIR/tags.csv, DIR/chores.csv, DIR/uturn.csv)\n");
}

bool parse_double(const char* s, double* out) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s, &end);
  if (end == s || *end != '\0' || errno != 0 || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

// mkdir -p: creates the missing parents too. False with errno set on failure.
bool make_dirs(const std::string& path) {
  for (std::size_t i = 1; i <= path.size(); ++i) {
    if (i < path.size() && path[i] != '/') continue;
    const std::string part = path.substr(0, i);
    if (::mkdir(part.c_str(), 0777) != 0 && errno != EEXIST) return false;
  }
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

// "R,P,Y" in degrees, each within +-180, into radians.
bool parse_rpy_deg(const char* s, hips::Vec3* out) {
  const std::string text = s;
  hips::Vec3 v;
  std::size_t start = 0;
  for (int i = 0; i < 3; ++i) {
    const std::size_t comma = text.find(',', start);
    if ((i < 2) != (comma != std::string::npos)) return false;
    const std::string part = text.substr(start, i < 2 ? comma - start : std::string::npos);
    double d = 0.0;
    if (!parse_double(part.c_str(), &d) || std::fabs(d) > 180.0) return false;
    v[i] = d * hips::kDegToRad;
    start = comma + 1;
  }
  *out = v;
  return true;
}

bool parse_u64(const char* s, uint64_t* out) {
  char* end = nullptr;
  errno = 0;
  if (*s == '-') return false;
  const unsigned long long v = std::strtoull(s, &end, 10);
  if (end == s || *end != '\0' || errno != 0) return false;
  *out = v;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace hips::sim;
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  const std::string first = argv[1];
  if (first == "-h" || first == "--help") {
    usage(stdout);
    return 0;
  }
  ScenarioOptions opt;
  if (!parse_scenario(first, &opt.scenario)) {
    std::fprintf(stderr,
                 "hips-sim: unknown scenario '%s' (ring, office, steel, straight, work, uturn, "
                 "walk-work)\n",
                 argv[1]);
    return 2;
  }
  std::string out_dir;
  bool have_seed = false;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "hips-sim: %s needs a value\n", name);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--seed") {
      const char* v = value("--seed");
      if (!parse_u64(v, &opt.seed)) {
        std::fprintf(stderr, "hips-sim: --seed: '%s' is not a non-negative integer\n", v);
        return 2;
      }
      have_seed = true;
    } else if (a == "--out") {
      out_dir = value("--out");
    } else if (a == "--speed") {
      const char* v = value("--speed");
      if (!parse_double(v, &opt.speed_mps) || !(opt.speed_mps > 0.05 && opt.speed_mps < 3.0)) {
        std::fprintf(stderr, "hips-sim: --speed: '%s' is not a speed in (0.05, 3) m/s\n", v);
        return 2;
      }
    } else if (a == "--duration-scale") {
      const char* v = value("--duration-scale");
      if (!parse_double(v, &opt.duration_scale) ||
          !(opt.duration_scale > 0.0 && opt.duration_scale <= 20.0)) {
        std::fprintf(stderr, "hips-sim: --duration-scale: '%s' is not in (0, 20]\n", v);
        return 2;
      }
    } else if (a == "--walker-k") {
      const char* v = value("--walker-k");
      if (!parse_double(v, &opt.walker_k) || !(opt.walker_k >= 0.2 && opt.walker_k <= 0.8)) {
        std::fprintf(stderr, "hips-sim: --walker-k: '%s' is not a Weinberg K in [0.2, 0.8]\n", v);
        return 2;
      }
    } else if (a == "--stand-upright") {
      opt.stand_upright = true;
    } else if (a == "--heel-strike") {
      const char* v = value("--heel-strike");
      if (!parse_double(v, &opt.heel_strike_gain) ||
          !(opt.heel_strike_gain >= 0.0 && opt.heel_strike_gain <= 3.0)) {
        std::fprintf(stderr, "hips-sim: --heel-strike: '%s' is not a gain in [0, 3]\n", v);
        return 2;
      }
    } else if (a == "--mount-error") {
      const char* v = value("--mount-error");
      if (!parse_rpy_deg(v, &opt.mount_error_rpy_rad)) {
        std::fprintf(
            stderr, "hips-sim: --mount-error: '%s' is not ROLL,PITCH,YAW in degrees (|.| <= 180)\n",
            v);
        return 2;
      }
    } else if (a == "--turn") {
      const char* v = value("--turn");
      if (!parse_turn_style(v, &opt.turn_style)) {
        std::fprintf(stderr, "hips-sim: --turn: '%s' is not drawn, pivot or arc\n", v);
        return 2;
      }
    } else if (a == "--gait-variety") {
      opt.gait_variety = true;
    } else if (a == "--gait-seed") {
      const char* v = value("--gait-seed");
      if (!parse_u64(v, &opt.gait_seed) || opt.gait_seed == 0) {
        std::fprintf(stderr, "hips-sim: --gait-seed: '%s' is not a positive integer\n", v);
        return 2;
      }
    } else if (a == "--no-mag") {
      opt.with_mag = false;
    } else if (a == "--start-walking") {
      opt.start_walking = true;
    } else if (a == "--ideal") {
      opt.use_given_errors = true;
      opt.errors = SensorErrors::ideal();
    } else if (a == "--tags") {
      const char* v = value("--tags");
      if (!parse_tag_set(v, &opt.tags)) {
        std::fprintf(stderr, "hips-sim: --tags: '%s' is not all, all-but-one, corners, corridor\n",
                     v);
        return 2;
      }
      if (opt.scenario == Scenario::kSteelBuilding && opt.tags != TagSet::kCorners &&
          opt.tags != TagSet::kNone) {
        std::fprintf(stderr, "hips-sim: --tags: steel has only 'corners'\n");
        return 2;
      }
      if (opt.scenario == Scenario::kStraight30m && opt.tags != TagSet::kNone) {
        std::fprintf(stderr, "hips-sim: --tags: straight has no tags\n");
        return 2;
      }
    } else if (a == "-h" || a == "--help") {
      usage(stdout);
      return 0;
    } else {
      std::fprintf(stderr, "hips-sim: unknown option '%s'\n", argv[i]);
      usage(stderr);
      return 2;
    }
  }
  if (opt.scenario == Scenario::kUturn && opt.start_walking) {
    std::fprintf(stderr, "hips-sim: --start-walking: uturn starts from a stand\n");
    return 2;
  }
  if (opt.gait_seed != 0 && !opt.gait_variety) {
    std::fprintf(stderr, "hips-sim: --gait-seed needs --gait-variety\n");
    return 2;
  }
  if (!have_seed || out_dir.empty()) {
    std::fprintf(stderr, "hips-sim: --seed and --out are required\n");
    return 2;
  }
  if (!make_dirs(out_dir)) {
    std::fprintf(stderr, "hips-sim: %s: cannot create: %s\n", out_dir.c_str(),
                 std::strerror(errno));
    return 1;
  }
  const auto t0 = std::chrono::steady_clock::now();
  WalkResult r;
  std::string err;
  if (!write_walk(opt, out_dir, &r, &err)) {
    std::fprintf(stderr, "hips-sim: %s\n", err.c_str());
    return 1;
  }
  const double cpu = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "%s seed %llu: path %.1f m, %ld true steps, duration %.1f s, %zu checkpoints, "
      "%ld imu / %ld mag / %ld tag rows, %zu tags (%.2f s)\n",
      scenario_name(opt.scenario), static_cast<unsigned long long>(opt.seed), r.path_length_m,
      r.true_steps, r.duration_s, r.checkpoints.size(), r.imu_rows, r.mag_rows, r.tag_rows,
      r.tags.size(), cpu);
  return 0;
}
