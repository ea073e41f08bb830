// Issue 14: bad values never corrupt an output or silence the unit. One regression test per
// finding (each failed before its fix), at the boundary where the value enters.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <charconv>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include "base/parse.hpp"
#include "base/ranges.hpp"
#include "firmware/app/config.hpp"
#include "firmware/app/track.hpp"
#include "firmware/calibration/calibration_file.hpp"
#include "firmware/cli/commands.hpp"
#include "firmware/cli/replay_session.hpp"
#include "firmware/device/state_file.hpp"
#include "firmware/exports/geodetic.hpp"
#include "firmware/exports/map_formats.hpp"
#include "firmware/exports/track.hpp"
#include "tests/exports/mini_json.hpp"
#include "tests/faults/fault_util.hpp"

namespace hips::faults {
namespace {

constexpr const char* kBom = "\xEF\xBB\xBF";

int run(int (*cmd)(int, char**), std::vector<std::string> args) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return cmd(static_cast<int>(argv.size()), argv.data());
}

std::string track_text_of(const app::TrackRow& row) {
  const std::string path = temp_path("values_track_row.csv");
  std::FILE* f = std::fopen(path.c_str(), "wb");
  app::CsvTrackWriter w(f, nullptr);
  w.on_row(row);
  std::fclose(f);
  return read_file(path);
}

// Finding 1: a position beyond ~1e100 wrote up to 420 bytes of a 256-byte stack buffer into
// every track row. Now the row is whole: one line, twelve fields, no stray bytes.
TEST(ValueFaults, HugePositionGivesAWholeTrackRowNotStackBytes) {
  app::TrackRow row;
  row.t_us = 1;
  row.x = 1e300;
  row.y = -1e300;
  row.var_x = 1e308;
  const std::string text = track_text_of(row);
  const std::string body = text.substr(std::string(app::kTrackHeader).size());
  EXPECT_EQ(std::count(body.begin(), body.end(), '\n'), 1) << body.size();
  EXPECT_EQ(body.back(), '\n');
  const std::string header = app::kTrackHeader;
  EXPECT_EQ(std::count(body.begin(), body.end(), ','),
            std::count(header.begin(), header.end(), ','));
  EXPECT_EQ(body.find('\0'), std::string::npos);
  // A buffer too small for the row: nothing, not a length past its end.
  char small[256];
  EXPECT_EQ(app::format_track_row(row, small, sizeof small), 0u);
}

// --start=1e300,1e300 reached the track writer; now it is a usage error.
TEST(ValueFaults, StartOutsideTheSiteFrameIsAUsageError) {
  const std::string rec = temp_path("values_start.csv");
  SynthWalk w;
  w.seconds = 3.0;
  ASSERT_TRUE(write_walk(rec, w));
  EXPECT_EQ(run(cli::cmd_replay, {"replay", rec, "--start=1e300,1e300", "-q", "-o", "/dev/null"}),
            2);
  EXPECT_EQ(run(cli::cmd_replay, {"replay", rec, "--start=10,20,1e9", "-q", "-o", "/dev/null"}), 2);
  EXPECT_EQ(run(cli::cmd_replay, {"replay", rec, "--start=10,20,90", "-q", "-o", "/dev/null"}), 0);
}

std::string with_metadata(const std::string& name, const std::string& meta) {
  SynthWalk w;
  w.seconds = 3.0;
  const std::string rec = temp_path(name);
  EXPECT_TRUE(write_walk(rec, w));
  std::string text = read_file(rec);
  const std::size_t nl = text.find('\n');
  text.insert(nl + 1, meta);
  EXPECT_TRUE(write_file(rec, text));
  return rec;
}

int replay_rc(const std::string& rec, std::string& err) {
  cli::ReplayOptions o;
  o.recording = rec;
  o.diag = nullptr;
  cli::ReplayResult r;
  CheckingSink sink;
  return cli::run_replay(o, &sink, &r, &err);
}

// `# start: 1e300,...` of a resumed recording, `# step-k: 1e300`, `# start-sigma-m: 1e300`:
// refused, naming the metadata key, instead of steering the replay.
TEST(ValueFaults, RecordingMetadataOutsideThePhysicalRangesIsRefused) {
  std::string err;
  const std::string resumed = "# resumed-from: u1-0001.csv\n";
  struct Case {
    const char* meta;
    const char* key;
  };
  const Case cases[] = {
      {"# start: 1e300,1e300\n# start-sigma-m: 1\n", "'# start'"},
      {"# start: 1,2\n# start-sigma-m: 1e300\n", "'# start-sigma-m'"},
      {"# start: 1,2,1e9\n# start-sigma-m: 1\n", "'# start'"},
  };
  for (const Case& c : cases) {
    const std::string rec = with_metadata("values_meta.csv", resumed + c.meta);
    EXPECT_EQ(replay_rc(rec, err), cli::kExitInput) << c.meta;
    EXPECT_NE(err.find(c.key), std::string::npos) << err;
    EXPECT_NE(err.find("outside"), std::string::npos) << err;
  }
  const std::string rec = with_metadata("values_meta_k.csv", "# step-k: 1e300\n");
  EXPECT_EQ(replay_rc(rec, err), cli::kExitInput);
  EXPECT_NE(err.find("'# step-k'"), std::string::npos) << err;
  const std::string ok =
      with_metadata("values_meta_ok.csv", resumed + "# start: 1,2,30\n# start-sigma-m: 2\n");
  EXPECT_EQ(replay_rc(ok, err), cli::kExitOk) << err;
}

// A 9e18 us span printed "-2147483648 min".
TEST(ValueFaults, AHugeTimeSpanIsSummarisedWithoutOverflow) {
  cli::ReplayOptions o;
  o.recording = "r.csv";
  cli::ReplayResult r;
  r.nav.first_t_us = 0;
  r.nav.last_t_us = 9'000'000'000'000'000'000;
  EXPECT_NE(cli::replay_summary(o, r).find(": 150000000000 min 00.0 s"), std::string::npos)
      << cli::replay_summary(o, r);
  r.nav.first_t_us = std::numeric_limits<int64_t>::min();
  r.nav.last_t_us = std::numeric_limits<int64_t>::max();  // a wrapping difference: saturates
  EXPECT_EQ(cli::replay_summary(o, r).find(" -"), std::string::npos);
}

// State file: x=1e300 silenced the pose stream on the unit; wall_ns=INT64_MIN overflowed.
TEST(ValueFaults, StateFileValuesAreRangeCheckedAndTheDowntimeSaturates) {
  const std::string d = hips::test::fresh_dir("values_state");
  device::SavedPose s;
  s.x = 1e300;
  std::string err;
  ASSERT_TRUE(device::save_pose(d + "/state.txt", s, &err)) << err;
  EXPECT_FALSE(device::load_pose(d + "/state.txt", &err));
  EXPECT_NE(err.find("state.txt:5: x: "), std::string::npos) << err;
  EXPECT_NE(err.find("outside"), std::string::npos) << err;
  s.x = 0.0;
  s.sigma_m = 1e300;
  ASSERT_TRUE(device::save_pose(d + "/state.txt", s, &err));
  EXPECT_FALSE(device::load_pose(d + "/state.txt", &err));
  EXPECT_NE(err.find("sigma_m"), std::string::npos) << err;

  s.sigma_m = 1.0;
  s.wall_ns = std::numeric_limits<int64_t>::min();
  const device::ResumeDecision dec = device::decide_resume(s, 1'700'000'000'000'000'000, {});
  EXPECT_FALSE(dec.resume) << dec.why;  // before: UB, and in Release a resume with no growth
  s.wall_ns = std::numeric_limits<int64_t>::max();
  EXPECT_TRUE(device::decide_resume(s, std::numeric_limits<int64_t>::min(), {}).resume);
}

// state.txt.tmp was opened O_CREAT|O_TRUNC and followed a planted symlink.
TEST(ValueFaults, StateFileNeverWritesThroughAPlantedSymlink) {
  const std::string d = hips::test::fresh_dir("values_symlink");
  const std::string victim = d + "/victim.txt";
  ASSERT_TRUE(write_file(victim, "precious\n"));
  ASSERT_EQ(::symlink(victim.c_str(), (d + "/state.txt.tmp").c_str()), 0);
  device::SavedPose s;
  std::string err;
  ASSERT_TRUE(device::save_pose(d + "/state.txt", s, &err)) << err;
  EXPECT_EQ(read_file(victim), "precious\n");
  EXPECT_TRUE(device::load_pose(d + "/state.txt", &err)) << err;
}

TEST(ValueFaults, StateFileWithABomIsRead) {
  const std::string d = hips::test::fresh_dir("values_state_bom");
  device::SavedPose s;
  s.x = 3.5;
  std::string err;
  ASSERT_TRUE(device::save_pose(d + "/state.txt", s, &err));
  ASSERT_TRUE(write_file(d + "/bom.txt", kBom + read_file(d + "/state.txt")));
  const auto got = device::load_pose(d + "/bom.txt", &err);
  ASSERT_TRUE(got) << err;
  EXPECT_EQ(got->x, 3.5);
}

// UDP port 99999 silently became 34463 on the unit.
TEST(ValueFaults, ConfigurationPortOutside16BitsIsRefusedWithItsLine) {
  const std::string p = temp_path("values_port.toml");
  ASSERT_TRUE(write_file(p, "[walker]\nstep_k = 0.5\n[output]\nudp = \"10.0.0.1:99999\"\n"));
  app::Config cfg;
  std::string err;
  EXPECT_FALSE(app::load_config(p, cfg, &err));
  EXPECT_NE(err.find("values_port.toml:4: output.udp"), std::string::npos) << err;
  EXPECT_NE(err.find("1..65535"), std::string::npos) << err;
  ASSERT_TRUE(write_file(p, "[output]\nudp = \"10.0.0.1:10110\"\n"));
  EXPECT_TRUE(app::load_config(p, cfg, &err)) << err;
  ASSERT_TRUE(write_file(p, "[output]\nudp = \"\"\n"));  // "" = off
  EXPECT_TRUE(app::load_config(p, cfg, &err)) << err;
}

// Configs were read unbounded: /dev/zero or a FIFO hung, 2 GB ended in bad_alloc, a 10 MB bad
// field was echoed whole.
TEST(ValueFaults, ConfigurationIsReadBounded) {
  app::Config cfg;
  std::string err;
  EXPECT_FALSE(app::load_config("/dev/zero", cfg, &err));
  EXPECT_NE(err.find("not a regular file"), std::string::npos) << err;
  const std::string fifo = temp_path("values_fifo.toml");
  ::unlink(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_FALSE(app::load_config(fifo, cfg, &err));  // returns: no writer is waited for
  EXPECT_NE(err.find("not a regular file"), std::string::npos) << err;
  ::unlink(fifo.c_str());

  const std::string big = temp_path("values_big.toml");
  ASSERT_TRUE(write_file(big, "[walker]\nstep_k = 0.5\n# " + std::string(3u << 20, 'x') + "\n"));
  EXPECT_FALSE(app::load_config(big, cfg, &err));
  EXPECT_NE(err.find("more than the limit"), std::string::npos) << err.substr(0, 200);
  EXPECT_LT(err.size(), 300u);

  ASSERT_TRUE(write_file(big, "[site]\ntags = " + std::string(900'000, '9') + "\n"));
  EXPECT_FALSE(app::load_config(big, cfg, &err));
  EXPECT_LT(err.size(), 300u) << err.substr(0, 300);
  EXPECT_NE(err.find(":2:"), std::string::npos) << err;
}

TEST(ValueFaults, ConfigurationAndCalibrationWithABomAreRead) {
  const std::string p = temp_path("values_bom.toml");
  ASSERT_TRUE(write_file(p, std::string(kBom) + "[walker]\nstep_k = 0.61\n"));
  app::Config cfg;
  std::string err;
  ASSERT_TRUE(app::load_config(p, cfg, &err)) << err;
  EXPECT_EQ(cfg.step_k.value_or(0.0), 0.61);
  const std::string c = temp_path("values_bom_cal.toml");
  ASSERT_TRUE(write_file(
      c, std::string(kBom) + "[hips-calibration]\nversion = 1\n[walker]\nstep_k = 0.55\n"));
  calibration::Calibration cal;
  ASSERT_TRUE(calibration::read_calibration(c, &cal, &err)) << err;
  EXPECT_EQ(cal.walker.step_k, 0.55);
}

// Calibration entries of 1e300 were accepted (an accelerometer bias of 1e308 then rejected every
// sample); matrices are now checked for conditioning.
TEST(ValueFaults, CalibrationValuesOutsideThePhysicalRangesAreRefused) {
  const std::string head = "[hips-calibration]\nversion = 1\n";
  const std::string id = "[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]";
  struct Case {
    std::string body;
    const char* key;
  };
  const Case cases[] = {
      {"[accelerometer]\nbias = [1e308, 0.0, 0.0]\nmatrix = " + id + "\n", "[accelerometer] bias"},
      {"[accelerometer]\nbias = [0.0, 0.0, 0.0]\nmatrix = [[10.0, 0.0, 0.0], [0.0, 1.0, 0.0], "
       "[0.0, 0.0, 1.0]]\n",
       "[accelerometer] matrix"},
      {"[gyroscope]\nbias = [0.0, 0.5, 0.0]\n", "[gyroscope] bias"},
      {"[magnetometer]\nhard_iron = [0.0, 0.0, 5000.0]\nsoft_iron = " + id + "\n",
       "[magnetometer] hard_iron"},
      {"[magnetometer]\nhard_iron = [0.0, 0.0, 0.0]\nsoft_iron = [[1.0, 0.0, 0.0], [0.0, 0.1, "
       "0.0], [0.0, 0.0, 1.0]]\n",
       "[magnetometer] soft_iron"},
      {"[magnetometer]\nhard_iron = [0.0, 0.0, 0.0]\nsoft_iron = " + id + "\nfield_ut = 1e300\n",
       "[magnetometer] field_ut"},
      {"[walker]\nstep_k = 1e300\n", "[walker] step_k"},
  };
  for (const Case& c : cases) {
    calibration::Calibration cal;
    std::string err;
    EXPECT_FALSE(calibration::parse_calibration(head + c.body, "cal.toml", &cal, &err)) << c.body;
    EXPECT_NE(err.find(std::string("cal.toml:")), std::string::npos) << err;
    EXPECT_NE(err.find(c.key), std::string::npos) << err;
  }
}

// `calibrate-step --distance 1e308` printed k=3.4e147.
TEST(ValueFaults, CalibrateStepRefusesAnImpossibleDistance) {
  const std::string rec = temp_path("values_cal_walk.csv");
  SynthWalk w;
  w.seconds = 3.0;
  ASSERT_TRUE(write_walk(rec, w));
  EXPECT_EQ(run(cli::cmd_calibrate_step, {"calibrate-step", rec, "--distance", "1e308"}), 2);
}

// `export --origin 48,11,1e308` wrote lat="nan".
TEST(ValueFaults, OriginOffTheEarthIsRefused) {
  exports::Geodetic g;
  std::string err;
  EXPECT_FALSE(exports::parse_origin("48,11,1e308", g, err));
  EXPECT_NE(err.find("altitude"), std::string::npos) << err;
  EXPECT_TRUE(exports::parse_origin("48,11,520", g, err)) << err;
}

std::string track_csv(const std::string& rows) {
  return "t_us,x,y,z,heading_deg,var_x,cov_xy,var_y,activity,steps,step_len_m,event\n" + rows;
}

// A track with |x| = 1e308 gave `nan` in GeoJSON (invalid JSON): the row is refused with its
// line and field, and the GeoJSON of the rest parses.
TEST(ValueFaults, TrackRowsOutsideThePhysicalRangesAreRefusedAndGeoJsonStaysValid) {
  std::istringstream in(
      track_csv("0,0.0,0.0,0.0,0.0,0.1,0.0,0.1,still,0,,start\n"
                "10,1e308,0.0,0.0,0.0,0.1,0.0,0.1,walk,1,0.7,step\n"
                "20,1.0,1.0,0.0,0.0,0.1,0.0,0.1,walk,2,0.7,end\n"));
  exports::Track t;
  exports::TrackReadReport rep;
  ASSERT_TRUE(exports::read_track_csv(in, "t.csv", t, rep));
  EXPECT_EQ(t.rows.size(), 2u);
  ASSERT_EQ(rep.errors.size(), 1u);
  EXPECT_NE(rep.errors[0].find("t.csv:3: field 'x'"), std::string::npos) << rep.errors[0];
  // A damaged in-memory track (not from the reader): still no NaN in the JSON.
  t.rows[1].x = std::numeric_limits<double>::infinity();
  std::ostringstream os;
  exports::write_geojson(os, t, exports::EnuFrame({48.0, 11.0, 500.0}), {});
  test::JValue v;
  std::string perr;
  EXPECT_TRUE(test::parse_json(os.str(), v, perr)) << perr << os.str();
  EXPECT_EQ(os.str().find("nan"), std::string::npos);
}

// Files saved as Excel's "CSV UTF-8" start with a BOM.
TEST(ValueFaults, TracksAndCheckpointsWithABomAreRead) {
  std::istringstream in(kBom + track_csv("0,0.0,0.0,0.0,0.0,0.1,0.0,0.1,still,0,,start\n"));
  exports::Track t;
  exports::TrackReadReport rep;
  EXPECT_TRUE(exports::read_track_csv(in, "t.csv", t, rep)) << rep.fatal;
  const std::string cps = temp_path("values_cps.csv");
  const std::string trk = temp_path("values_trk.csv");
  ASSERT_TRUE(write_file(cps, std::string(kBom) + "name,t_us,x,y\ncp0,0,0,0\n"));
  ASSERT_TRUE(write_file(trk, std::string(kBom) + "t_us,x,y\n0,0,0\n"));
  EXPECT_EQ(run(cli::cmd_eval, {"eval", cps, trk}), 0);
}

TEST(ValueFaults, RangeTableHasAReasonForEveryRange) {
  for (const base::Range* r : base::ranges::kAll) {
    EXPECT_LT(r->lo, r->hi) << r->quantity;
    EXPECT_GT(std::string(r->reason).size(), 4u) << r->quantity;
    EXPECT_FALSE(base::in_range(*r, std::nan(""))) << r->quantity;
    EXPECT_FALSE(base::in_range(*r, r->hi * 2 + 1)) << r->quantity;
  }
  EXPECT_LT(base::quote(std::string(10'000'000, 'a')).size(), 80u);
}

// The bounded line reader every text input of the values branch uses: a BOM dropped on the first
// line only, CR dropped, a last line without newline kept, a line over the limit reported and
// skipped (the next line read normally).
TEST(ValueFaults, LineReaderIsBoundedAndBomAware) {
  std::istringstream in(std::string(kBom) + "a,b\r\n" + std::string(100, 'x') + "\n" + kBom +
                        "c\nlast");
  base::LineReader r(in, 64);
  std::string_view l;
  ASSERT_TRUE(r.next(l));
  EXPECT_EQ(l, "a,b");
  ASSERT_TRUE(r.next(l));
  EXPECT_TRUE(r.too_long());
  EXPECT_EQ(r.line_no(), 2);
  ASSERT_TRUE(r.next(l));
  EXPECT_FALSE(r.too_long());
  EXPECT_EQ(l, std::string(kBom) + "c");  // only the file's first line may carry the mark
  ASSERT_TRUE(r.next(l));
  EXPECT_EQ(l, "last");
  EXPECT_FALSE(r.next(l));
  EXPECT_EQ(r.line_no(), 4);
  std::istringstream exact(std::string(64, 'y') + "\n");  // exactly the limit: accepted
  base::LineReader r2(exact, 64);
  ASSERT_TRUE(r2.next(l));
  EXPECT_FALSE(r2.too_long());
  EXPECT_EQ(l.size(), 64u);
}

TEST(ValueFaults, ParseDoubleGivesFromCharsBitsForEveryPlainDecimal) {
  // parse_double's fast path for plain decimals must give exactly the double std::from_chars
  // gives (the exports read every number of a track through it).
  std::mt19937_64 rng(14);
  auto same_bits = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  std::vector<std::string> texts = {"0",
                                    "-0",
                                    "0.000",
                                    "-0.000",
                                    "000123.4500",
                                    "1.",
                                    ".5",
                                    "-.5",
                                    "1e5",
                                    "1.2.3",
                                    "-",
                                    "",
                                    "12a",
                                    "999999999999999",
                                    "9999999999999999",
                                    "0.000000000000001",
                                    "123456789.012345",
                                    "1234567890.123456",
                                    "4503599627370497.5"};
  for (int i = 0; i < 200000; ++i) {
    std::string t = rng() % 2 ? "-" : "";
    const int before = 1 + static_cast<int>(rng() % 12), after = static_cast<int>(rng() % 9);
    for (int k = 0; k < before; ++k) t += static_cast<char>('0' + rng() % 10);
    if (after > 0) t += '.';
    for (int k = 0; k < after; ++k) t += static_cast<char>('0' + rng() % 10);
    texts.push_back(t);
  }
  for (const std::string& t : texts) {
    double want = 0.0, got = 0.0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), want);
    const bool want_ok = r.ec == std::errc() && r.ptr == t.data() + t.size();
    ASSERT_EQ(base::parse_double(t, got), want_ok) << t;
    if (want_ok) {
      ASSERT_TRUE(same_bits(got, want)) << t << ": " << got << " vs " << want;
    }
  }
}

}  // namespace
}  // namespace hips::faults
