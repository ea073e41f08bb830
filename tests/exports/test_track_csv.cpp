#include <gtest/gtest.h>

#include <sstream>

#include "firmware/exports/track.hpp"

namespace hips::exports {
namespace {

bool read(const std::string& text, Track& t, TrackReadReport& r) {
  std::istringstream in(text);
  return read_track_csv(in, "track.csv", t, r);
}

TEST(ExportTrackCsv, ReadsTheSpecHeaderInAnyOrder) {
  Track t;
  TrackReadReport r;
  ASSERT_TRUE(
      read("event,steps,t_us,x,y,heading_deg,var_x,cov_xy,var_y,activity,extra,z,step_len_m\n"
           "start,0,1000,0.5,-1.25,90,0.01,0,0.01,still,zzz,0,\n"
           "step,1,600000,1.2,-1.25,89.5,0.02,0.001,0.03,walk,,0,0.7\n"
           "tag,1,700000,1.0,-1.0,89.5,0.25,,0.25,walk,,,\n",
           t, r))
      << r.fatal;
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_TRUE(t.has_z && t.has_cov && t.has_activity && t.has_step_len);
  EXPECT_EQ(t.rows[0].t_us, 1000);
  EXPECT_EQ(t.rows[0].event, TrackEvent::kStart);
  EXPECT_EQ(t.rows[0].activity, Activity::kStill);
  EXPECT_DOUBLE_EQ(t.rows[1].x, 1.2);
  EXPECT_DOUBLE_EQ(t.rows[1].cov_xy, 0.001);
  EXPECT_DOUBLE_EQ(t.rows[1].step_len_m, 0.7);
  EXPECT_EQ(t.rows[1].steps, 1);
  EXPECT_TRUE(std::isnan(t.rows[0].step_len_m));
  EXPECT_TRUE(std::isnan(t.rows[2].cov_xy));
  EXPECT_TRUE(t.rows[2].has_cov());  // a missing cov_xy counts as 0
  EXPECT_DOUBLE_EQ(t.rows[2].cov()(0, 1), 0.0);
  EXPECT_EQ(t.rows[2].event, TrackEvent::kTag);
  EXPECT_TRUE(std::isnan(t.rows[2].z));
  EXPECT_EQ(r.rows_bad, 0);
}

// The estimated mounting: an empty field until the gait has shown it, then degrees (2 decimals);
// read back by name, and refused beyond a turn like the heading.
TEST(ExportTrackCsv, TheEstimatedMountingIsWrittenAndReadBack) {
  TrackRow row;
  row.t_us = 5;
  row.z = row.var_x = row.cov_xy = row.var_y = 0.0;
  row.activity = Activity::kWalk;
  row.event = TrackEvent::kStep;
  char buf[kTrackRowMax];
  std::string text = kTrackHeader;
  text.append(buf, format_track_row(row, buf, sizeof buf));
  EXPECT_EQ(text.substr(text.size() - 7), ",step,\n");
  row.mount_deg = -22.456;
  const std::string with_mount(buf, format_track_row(row, buf, sizeof buf));
  EXPECT_EQ(with_mount.substr(with_mount.size() - 13), ",step,-22.46\n");
  text += with_mount;
  Track t;
  TrackReadReport r;
  ASSERT_TRUE(read(text, t, r)) << r.fatal;
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_TRUE(std::isnan(t.rows[0].mount_deg));
  EXPECT_DOUBLE_EQ(t.rows[1].mount_deg, -22.46);
  EXPECT_FALSE(read(std::string(kTrackHeader) + "0,0,0,0,0,0,0,0,walk,1,,step,400\n", t, r));
  ASSERT_FALSE(r.errors.empty());
  EXPECT_NE(r.errors[0].find("field 'mount_deg'"), std::string::npos) << r.errors[0];
}

TEST(ExportTrackCsv, MinimalColumns) {
  Track t;
  TrackReadReport r;
  ASSERT_TRUE(read("t_us,x,y,heading_deg,steps,event\n0,0,0,0,0,start\n10,1,0,0,1,\n", t, r));
  EXPECT_FALSE(t.has_cov);
  EXPECT_FALSE(t.rows[0].has_cov());
  EXPECT_TRUE(std::isnan(t.rows[0].cov()(0, 0)));
  EXPECT_EQ(t.rows[1].event, TrackEvent::kNone);
}

TEST(ExportTrackCsv, MissingRequiredColumnIsFatalAndNamed) {
  Track t;
  TrackReadReport r;
  EXPECT_FALSE(read("t_us,x,y,steps,event\n0,0,0,0,start\n", t, r));
  EXPECT_NE(r.fatal.find("track.csv:1"), std::string::npos) << r.fatal;
  EXPECT_NE(r.fatal.find("heading_deg"), std::string::npos) << r.fatal;
  EXPECT_FALSE(read("t_us,x,y,x,heading_deg,steps,event\n", t, r));
  EXPECT_NE(r.fatal.find("twice"), std::string::npos) << r.fatal;
}

TEST(ExportTrackCsv, BadRowsNameLineAndFieldAndAreSkipped) {
  Track t;
  TrackReadReport r;
  ASSERT_TRUE(
      read("t_us,x,y,heading_deg,steps,event,activity\n"
           "0,0,0,0,0,start,still\n"
           "100,abc,0,0,1,step,walk\n"  // line 3: x
           "200,1,0,0,2,step,walk\n"
           "300,1,0,0,2,step,run\n"     // line 5: activity
           "300,1,0,nan,3,step,walk\n"  // line 6: heading NaN
           "150,1,0,0,3,step,walk\n"    // line 7: backwards
           "400,1,0\n"                  // line 8: truncated
           "500,2,0,0,4,end,walk\n",
           t, r));
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_EQ(t.rows[1].t_us, 200);
  EXPECT_EQ(t.rows[2].t_us, 500);
  EXPECT_EQ(r.rows_bad, 5);
  EXPECT_EQ(r.rows_backwards, 1);
  ASSERT_EQ(r.errors.size(), 5u);
  EXPECT_NE(r.errors[0].find("track.csv:3: field 'x'"), std::string::npos) << r.errors[0];
  EXPECT_NE(r.errors[1].find("track.csv:5: field 'activity'"), std::string::npos) << r.errors[1];
  EXPECT_NE(r.errors[2].find("track.csv:6: field 'heading_deg'"), std::string::npos) << r.errors[2];
  EXPECT_NE(r.errors[3].find("track.csv:7: field 't_us'"), std::string::npos) << r.errors[3];
  EXPECT_NE(r.errors[4].find("track.csv:8:"), std::string::npos) << r.errors[4];
}

TEST(ExportTrackCsv, NothingUsableIsFatal) {
  Track t;
  TrackReadReport r;
  EXPECT_FALSE(read("", t, r));
  EXPECT_NE(r.fatal.find("no header"), std::string::npos);
  EXPECT_FALSE(read("t_us,x,y,heading_deg,steps,event\n", t, r));
  EXPECT_NE(r.fatal.find("no usable row"), std::string::npos);
  EXPECT_FALSE(read("t_us,x,y,heading_deg,steps,event\nx,0,0,0,0,start\n", t, r));
  EXPECT_FALSE(read_track_csv("/nonexistent/dir/track.csv", t, r));
  EXPECT_NE(r.fatal.find("/nonexistent/dir/track.csv"), std::string::npos);
}

TEST(ExportTrackCsv, NegativeVarianceRejected) {
  Track t;
  TrackReadReport r;
  ASSERT_TRUE(
      read("t_us,x,y,heading_deg,steps,event,var_x,var_y\n0,0,0,0,0,start,1,1\n"
           "1,0,0,0,0,,-1,1\n",
           t, r));
  EXPECT_EQ(t.rows.size(), 1u);
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_NE(r.errors[0].find("var_x"), std::string::npos);
}

TEST(ExportTrackCsv, CrLfAndCommentsTolerated) {
  Track t;
  TrackReadReport r;
  ASSERT_TRUE(
      read("# produced by hips replay\r\nt_us,x,y,heading_deg,steps,event\r\n0,0,0,0,0,start\r\n",
           t, r));
  EXPECT_EQ(t.rows.size(), 1u);
  EXPECT_EQ(t.rows[0].event, TrackEvent::kStart);
}

}  // namespace
}  // namespace hips::exports
