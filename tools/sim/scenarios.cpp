#include "tools/sim/scenarios.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace hips::sim {
namespace {

constexpr double kTagRange = 2.5;  // the design's r = 250 cm

std::string make_epc(int scenario_code, int index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "E200000000C0%02X%010X", scenario_code & 0xFF,
                static_cast<unsigned>(index));
  return buf;
}

TagSite make_tag(int scen, int index, double x, double y, double facing_deg) {
  TagSite t;
  t.epc = make_epc(scen, index);
  t.x = x;
  t.y = y;
  t.z = 1.0;
  t.facing_deg = facing_deg;
  t.range_m = kTagRange;
  return t;
}

void draw_earth(MagField& f, Rng& rng) {
  // Earth field 25..65 uT (equator to poles), dip 50..70 deg (mid latitudes).
  // (One draw per statement throughout: argument evaluation order is unspecified in C++, and
  // GCC and Clang differ, which would make the files depend on the compiler.)
  // Redraw combinations with a horizontal part under 14 uT (a weak field with a steep dip does not
  // occur on Earth: weak fields go with shallow dips), so the compass is usable outdoors.
  double b = 48.0, dip = 60.0 * kDegToRad;
  for (int i = 0; i < 100; ++i) {
    b = rng.uniform(25.0, 65.0);
    dip = rng.uniform(50.0, 70.0) * kDegToRad;
    if (b * std::cos(dip) >= 14.0) break;
  }
  f.set_earth(b, dip);
}

// Both walls of a straight corridor piece from a to b (centre line), half width hw.
void corridor_wall_dipoles(MagField& f, const Vec2& a, const Vec2& b, double hw, double per_m,
                           double k_lo, double k_hi, Rng& rng) {
  const Vec2 u = (b - a).normalized();
  const Vec2 n(-u.y(), u.x());  // left normal
  // The walls stop where the crossing corridor begins (else objects would sit in its middle).
  const Vec2 a2 = a + u * hw, b2 = b - u * hw;
  f.add_wall_dipoles(a2 + n * hw, b2 + n * hw, -n, per_m, k_lo, k_hi, rng);
  f.add_wall_dipoles(a2 - n * hw, b2 - n * hw, n, per_m, k_lo, k_hi, rng);
}

double speed_or(const ScenarioOptions& o, double dflt) {
  return o.speed_mps > 0.0 ? o.speed_mps : dflt;
}

// ----- ring: the design's trial ---------------------------------------------------------------
bool build_ring(const ScenarioOptions& opt, ScenarioSetup* out, std::string* /*err*/) {
  Rng g(opt.seed, kStreamGeometry);
  Rng stops(opt.seed, kStreamStops);
  const double W = g.uniform(30.0, 45.0);
  const double H = g.uniform(15.0, 25.0);
  // Places around the centre line, counter-clockwise starting after the start point S.
  const Vec2 S(0.5 * W, 0.0);
  const Vec2 places[8] = {Vec2(W, 0.0), Vec2(W, 0.5 * H),   Vec2(W, H),     Vec2(0.5 * W, H),
                          Vec2(0.0, H), Vec2(0.0, 0.5 * H), Vec2(0.0, 0.0), S};
  // 5..7 checkpoints per lap among the corners and mid-sides; S (index 7) always, as lap marker.
  bool selected[8] = {false, false, false, false, false, false, false, true};
  {
    int idx[7] = {0, 1, 2, 3, 4, 5, 6};
    for (int i = 6; i > 0; --i) std::swap(idx[i], idx[g.uniform_int(0, i)]);
    const int n = g.uniform_int(5, 7);
    for (int i = 0; i < n - 1; ++i) selected[idx[i]] = true;
  }
  const bool reverse = g.bernoulli(0.75);
  const double spin_sign = g.bernoulli(0.5) ? 1.0 : -1.0;
  const double target = 500.0 * opt.duration_scale;

  WalkPlan& plan = out->plan;
  plan.speed_mps = speed_or(opt, 0.7);
  plan.initial_stand_s = opt.initial_standstill_s > 0.0 ? opt.initial_standstill_s : 10.0;
  plan.final_stand_s = 8.0;
  Waypoint w0;
  w0.x = S.x();
  w0.y = S.y();
  w0.checkpoint = true;
  plan.waypoints.push_back(w0);
  double total = 0.0;
  Vec2 cur = S;
  bool ccw = true, reversed = false, done = false;
  const int ccw_order[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  const int cw_order[8] = {6, 5, 4, 3, 2, 1, 0, 7};
  for (int lap = 0; lap < 1000 && !done; ++lap) {
    const int* order = ccw ? ccw_order : cw_order;
    for (int k = 0; k < 8; ++k) {
      const int pi = order[k];
      const Vec2 P = places[pi];
      total += (P - cur).norm();
      cur = P;
      Waypoint w;
      w.x = P.x();
      w.y = P.y();
      if (selected[pi]) {
        w.stop_s = stops.uniform(5.0, 15.0);
        w.checkpoint = true;
      }
      plan.waypoints.push_back(w);
      if (total >= target && selected[pi]) {
        done = true;
        break;
      }
    }
    // Back at S: half way through, turn on the spot and walk the other way round.
    if (!done && reverse && !reversed && total >= 0.5 * target) {
      reversed = true;
      ccw = !ccw;
      plan.waypoints.back().spin_deg = 180.0 * spin_sign;
    }
  }

  // Tags: 9 on the corridor walls (1 m from the centre line), facing into the corridor, numbered
  // like the design's Figure 6 (T5 the one left out by "all-but-one"). The design's "corner" set
  // has 5 tags: our 4 corners plus T1 at the start (the entrance of the ring).
  if (opt.tags != TagSet::kNone) {
    std::vector<TagSite> all;
    all.push_back(make_tag(1, 1, 0.5 * W, -1.0, 90.0));       // T1 start, outer wall
    all.push_back(make_tag(1, 2, W + 1.0, -1.0, 135.0));      // T2 corner SE
    all.push_back(make_tag(1, 3, W + 1.0, 0.5 * H, 180.0));   // T3 mid east side
    all.push_back(make_tag(1, 4, W + 1.0, H + 1.0, 225.0));   // T4 corner NE
    all.push_back(make_tag(1, 5, 0.25 * W, H + 1.0, 270.0));  // T5 north side, outer wall
    all.push_back(make_tag(1, 6, -1.0, H + 1.0, 315.0));      // T6 corner NW
    all.push_back(make_tag(1, 7, -1.0, 0.5 * H, 0.0));        // T7 mid west side
    all.push_back(make_tag(1, 8, -1.0, -1.0, 45.0));          // T8 corner SW
    all.push_back(make_tag(1, 9, 0.75 * W, H - 1.0, 90.0));   // T9 north side, inner wall
    const bool corner[9] = {true, true, false, true, false, true, false, true, false};
    for (int i = 0; i < 9; ++i) {
      bool take = false;
      switch (opt.tags) {
        case TagSet::kAll: take = true; break;
        case TagSet::kAllButOne: take = (i != 4); break;
        case TagSet::kCorners: take = corner[i]; break;
        case TagSet::kCorridor: take = !corner[i]; break;
        case TagSet::kNone: break;
      }
      if (take) out->tags.push_back(all[static_cast<std::size_t>(i)]);
    }
  }

  Rng fr(opt.seed, kStreamField);
  draw_earth(out->field, fr);
  if (opt.mag_disturbances) {
    // Local anomalies near the walls (radiators, steel door frames, cabinets): ~3 per 10 m of
    // corridor (both walls), 3..12 uT m^3, so up to 10-25 uT within ~1 m of the wall and a few uT
    // in the corridor's middle.
    const Vec2 c[4] = {Vec2(0, 0), Vec2(W, 0), Vec2(W, H), Vec2(0, H)};
    for (int i = 0; i < 4; ++i)
      corridor_wall_dipoles(out->field, c[i], c[(i + 1) % 4], 1.0, 0.15, 3.0, 12.0, fr);
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, "ring corridor %.1f x %.1f m, 2 m wide", W, H);
  out->description = buf;
  return true;
}

// ----- office: corridor with rooms on both sides --------------------------------------------
bool build_office(const ScenarioOptions& opt, ScenarioSetup* out, std::string* /*err*/) {
  Rng g(opt.seed, kStreamGeometry);
  Rng stops(opt.seed, kStreamStops);
  const double Lc = g.uniform(40.0, 60.0);
  const double hw = 1.2;  // corridor half width
  struct Door {
    double x;
    double side;   // +1: rooms on the north (left when walking +x), -1 south
    double depth;  // how far into the room the walker goes, from the corridor wall
  };
  std::vector<Door> doors;
  for (double side : {1.0, -1.0}) {
    double x = g.uniform(2.5, 4.5);
    while (x < Lc - 2.5) {
      doors.push_back({x, side, g.uniform(3.0, 6.0)});
      x += g.uniform(4.0, 6.5);
    }
  }
  std::sort(doors.begin(), doors.end(), [](const Door& a, const Door& b) { return a.x < b.x; });
  const double target = g.uniform(300.0, 500.0) * opt.duration_scale;

  WalkPlan& plan = out->plan;
  plan.speed_mps = speed_or(opt, 1.0);
  plan.initial_stand_s = opt.initial_standstill_s > 0.0 ? opt.initial_standstill_s : 6.0;
  plan.final_stand_s = 6.0;
  auto add = [&](double x, double y, double stop_s, double spin, bool cp) {
    Waypoint w;
    w.x = x;
    w.y = y;
    w.stop_s = stop_s;
    w.spin_deg = spin;
    w.checkpoint = cp;
    plan.waypoints.push_back(w);
  };
  add(0.0, 0.0, 0.0, 0.0, true);
  double cur = 0.0, dir = 1.0, total = 0.0;
  std::vector<std::size_t> visited_rooms;
  for (int guard = 0; guard < 10000 && total < target; ++guard) {
    std::vector<std::size_t> ahead;
    for (std::size_t i = 0; i < doors.size(); ++i)
      if ((doors[i].x - cur) * dir >= 2.5) ahead.push_back(i);
    if (dir < 0.0) std::reverse(ahead.begin(), ahead.end());
    if (ahead.empty()) {
      // Corridor end: stop, turn on the spot, walk back.
      const double end = dir > 0.0 ? Lc : 0.0;
      total += std::fabs(end - cur);
      add(end, 0.0, stops.uniform(5.0, 10.0), g.bernoulli(0.5) ? 180.0 : -180.0, true);
      cur = end;
      dir = -dir;
      continue;
    }
    const std::size_t skip = static_cast<std::size_t>(g.uniform_int(0, 2));
    const Door& d = doors[ahead[std::min(skip, ahead.size() - 1)]];
    visited_rooms.push_back(static_cast<std::size_t>(&d - doors.data()));
    const double yd = d.side * (hw + d.depth);
    total += std::fabs(d.x - cur) + 2.0 * std::fabs(yd);
    add(d.x, 0.0, 0.0, 0.0, false);
    if (g.bernoulli(0.5)) {
      // U-turn with a 0.5 m radius at the far end of the room (out 1 m beside the way in).
      const bool cp = g.bernoulli(0.5);
      add(d.x, yd, cp ? stops.uniform(5.0, 12.0) : 0.0, 0.0, cp);
      add(d.x + dir * 1.0, yd, 0.0, 0.0, false);
      add(d.x + dir * 1.0, 0.0, 0.0, 0.0, false);
      cur = d.x + dir * 1.0;
      total += 1.0;
    } else {
      // Turn on the spot at the far end of the room (always a stop; usually a checkpoint).
      const double spin = g.bernoulli(0.5) ? 180.0 : -180.0;
      const bool cp = g.bernoulli(0.7);
      add(d.x, yd, stops.uniform(5.0, 12.0), spin, cp);
      add(d.x, 0.0, 0.0, 0.0, false);
      cur = d.x;
    }
  }
  // The walk ends standing in the corridor at the last door: a checkpoint.
  plan.waypoints.back().checkpoint = true;

  if (opt.tags != TagSet::kNone) {
    // Office deployment (any --tags choice): tags on the corridor walls every 8-12 m, alternating
    // sides, facing into the corridor, plus one on each end wall facing along it.
    Rng tg(opt.seed, kStreamTags + 100);
    int id = 1;
    out->tags.push_back(make_tag(2, id++, -1.0, 0.0, 0.0));
    double side = 1.0;
    for (double x = tg.uniform(4.0, 8.0); x < Lc - 3.0; x += tg.uniform(8.0, 12.0)) {
      out->tags.push_back(make_tag(2, id++, x, side * hw, side > 0.0 ? 270.0 : 90.0));
      side = -side;
    }
    out->tags.push_back(make_tag(2, id++, Lc + 1.0, 0.0, 180.0));
  }

  Rng fr(opt.seed, kStreamField);
  draw_earth(out->field, fr);
  if (opt.mag_disturbances) {
    corridor_wall_dipoles(out->field, Vec2(-1.0, 0.0), Vec2(Lc + 1.0, 0.0), hw, 0.25, 3.0, 15.0,
                          fr);
    // One steel object (cabinet, radiator) at the back wall of every room.
    for (const Door& d : doors) {
      const double yb = d.side * (hw + d.depth + 1.0);
      const double px = d.x + fr.uniform(-1.5, 1.5);
      const double pz = fr.uniform(0.3, 1.5);
      const double k = fr.uniform(5.0, 20.0);
      const double mx = fr.uniform(-1.0, 1.0);
      const double my = fr.uniform(-1.0, 1.0);
      const double mz = fr.uniform(-1.0, 1.0);
      const Vec3 m(mx, my, mz);
      out->field.add_dipole(Vec3(px, yb, pz),
                            k * (m.norm() > 1e-6 ? Vec3(m.normalized()) : Vec3(Vec3::UnitZ())));
    }
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, "office corridor %.1f m with %zu rooms", Lc, doors.size());
  out->description = buf;
  return true;
}

// ----- steel: a grid of corridors in a large steel-framed building --------------------------
bool build_steel(const ScenarioOptions& opt, ScenarioSetup* out, std::string* /*err*/) {
  Rng g(opt.seed, kStreamGeometry);
  Rng stops(opt.seed, kStreamStops);
  const double Wb = g.uniform(70.0, 90.0), Hb = g.uniform(50.0, 70.0);
  const double sx = g.uniform(15.0, 20.0), sy = g.uniform(15.0, 20.0);
  const int nx = static_cast<int>(std::floor(Wb / sx)) + 1;
  const int ny = static_cast<int>(std::floor(Hb / sy)) + 1;
  const double target = g.uniform(1050.0, 1250.0) * opt.duration_scale;

  WalkPlan& plan = out->plan;
  plan.speed_mps = speed_or(opt, 1.2);
  plan.initial_stand_s = opt.initial_standstill_s > 0.0 ? opt.initial_standstill_s : 6.0;
  plan.final_stand_s = 6.0;
  int ci = 0, cj = 0, pi = -1, pj = 0;
  Waypoint w0;
  w0.checkpoint = true;
  plan.waypoints.push_back(w0);
  double total = 0.0, since_cp = 0.0, next_cp = stops.uniform(60.0, 100.0);
  for (int guard = 0; guard < 100000 && total < target; ++guard) {
    // Neighbours except the one we came from; going straight on is as likely as any turn.
    int cand[4][2];
    int nc = 0;
    const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int ni = ci + di[k], nj = cj + dj[k];
      if (ni < 0 || nj < 0 || ni >= nx || nj >= ny) continue;
      if (ni == pi && nj == pj) continue;
      cand[nc][0] = ni;
      cand[nc][1] = nj;
      ++nc;
    }
    if (nc == 0) break;
    const int pick = g.uniform_int(0, nc - 1);
    pi = ci;
    pj = cj;
    ci = cand[pick][0];
    cj = cand[pick][1];
    const double seg = (ci != pi) ? sx : sy;
    total += seg;
    since_cp += seg;
    Waypoint w;
    w.x = ci * sx;
    w.y = cj * sy;
    if (since_cp >= next_cp) {
      w.stop_s = stops.uniform(5.0, 15.0);
      w.checkpoint = true;
      since_cp = 0.0;
      next_cp = stops.uniform(60.0, 100.0);
    }
    plan.waypoints.push_back(w);
  }
  plan.waypoints.back().checkpoint = true;

  if (opt.tags != TagSet::kNone) {
    // "corners": an omnidirectional tag on the column of every other corridor crossing
    // (checkerboard, which includes the building corners when nx, ny are odd).
    int id = 1;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        if ((i + j) % 2 == 0) {
          TagSite t = make_tag(3, id++, i * sx, j * sy, 0.0);
          t.facing_deg = std::nan("");
          out->tags.push_back(t);
        }
  }

  Rng fr(opt.seed, kStreamField);
  draw_earth(out->field, fr);
  if (opt.mag_disturbances) {
    // Disturbed everywhere: ~20 smooth modes (2-15 m), 10-20 uT per horizontal axis, plus a
    // building-wide offset, so the raw compass is wrong by tens of degrees in most places.
    const double rms = fr.uniform(10.0, 20.0);
    const double ox = fr.uniform(-8.0, 8.0);
    const double oy = fr.uniform(-8.0, 8.0);
    const double oz = fr.uniform(-5.0, 5.0);
    const Vec3 offset(ox, oy, oz);
    out->field.add_smooth_field(20, 2.0, 15.0, rms, offset, 1.0, fr);
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, "steel building %.0f x %.0f m, corridors every %.1f/%.1f m",
                (nx - 1) * sx, (ny - 1) * sy, sx, sy);
  out->description = buf;
  return true;
}

// ----- straight: the step-length calibration walk -------------------------------------------
bool build_straight(const ScenarioOptions& opt, ScenarioSetup* out, std::string* /*err*/) {
  WalkPlan& plan = out->plan;
  plan.speed_mps = speed_or(opt, 1.0);
  plan.initial_stand_s = opt.initial_standstill_s > 0.0 ? opt.initial_standstill_s : 5.0;
  plan.final_stand_s = 5.0;
  const double len = 30.0 * (opt.duration_scale > 0.0 ? opt.duration_scale : 1.0);
  Waypoint a, b;
  a.checkpoint = true;
  b.x = len;
  b.checkpoint = true;
  plan.waypoints = {a, b};
  Rng fr(opt.seed, kStreamField);
  draw_earth(out->field, fr);
  if (opt.mag_disturbances)
    corridor_wall_dipoles(out->field, Vec2(-2.0, 0.0), Vec2(len + 2.0, 0.0), 1.5, 0.25, 3.0, 15.0,
                          fr);
  char buf[96];
  std::snprintf(buf, sizeof buf, "straight %.1f m", len);
  out->description = buf;
  return true;
}

// ----- work: standing work without a step, then a short walk --------------------------------
// Chores one after another (random order and amplitudes within what a person does), 2-4 s of
// plain standing between them, 120 s x duration_scale in all; then 10 m to a checkpoint.
Chore draw_chore(Chore::Kind kind, double t0, Rng& r) {
  // Ranges per kind (Chore::Kind order): amplitude (rad or m), frequency (Hz, 0: none), duration.
  struct Range {
    double amp_lo, amp_hi, f_lo, f_hi, dur_lo, dur_hi;
  };
  static constexpr Range kRanges[] = {
      {60.0 * kDegToRad, 180.0 * kDegToRad, 0.0, 0.0, 0.0, 0.0},  // pivot: duration from its angle
      {15.0 * kDegToRad, 45.0 * kDegToRad, 0.3, 1.0, 6.0, 15.0},  // trunk twist
      {40.0 * kDegToRad, 80.0 * kDegToRad, 0.0, 0.0, 5.0, 10.0},  // bend
      {0.3, 0.5, 0.0, 0.0, 5.0, 12.0},                            // crouch
      {0.4, 0.5, 0.0, 0.0, 8.0, 20.0},                            // sit-stand
      {0.03, 0.08, 0.3, 0.8, 6.0, 15.0},                          // weight shift
      {0.03, 0.10, 0.5, 1.5, 6.0, 15.0},                          // hose work
  };
  const Range& g = kRanges[static_cast<int>(kind)];
  Chore c;
  c.kind = kind;
  c.t0 = t0;
  c.amp = r.uniform(g.amp_lo, g.amp_hi);
  if (g.f_hi > 0.0) c.freq = r.uniform(g.f_lo, g.f_hi);
  if (kind == Chore::Kind::kPivot) {
    if (r.uniform() < 0.5) c.amp = -c.amp;
    c.dur = 2.0 * std::fabs(c.amp) / (60.0 * kDegToRad) + 1.0;  // ~60 deg/s out and back
  } else {
    c.dur = r.uniform(g.dur_lo, g.dur_hi);
  }
  return c;
}

bool build_work(const ScenarioOptions& opt, ScenarioSetup* out, std::string* /*err*/) {
  WalkPlan& plan = out->plan;
  plan.speed_mps = speed_or(opt, 1.0);
  Rng r(opt.seed, kStreamChores);
  const double settle = opt.initial_standstill_s > 0.0 ? opt.initial_standstill_s : 6.0;
  const double total = 120.0 * (opt.duration_scale > 0.0 ? opt.duration_scale : 1.0);
  double t = settle;
  while (t - settle < total) {
    const auto kind = static_cast<Chore::Kind>(r.uniform_int(0, 6));
    plan.chores.push_back(draw_chore(kind, t, r));
    t += plan.chores.back().dur + r.uniform(2.0, 4.0);
  }
  plan.initial_stand_s = t;
  plan.final_stand_s = 5.0;
  Waypoint a, b;
  a.checkpoint = true;
  b.x = 10.0;
  b.checkpoint = true;
  plan.waypoints = {a, b};
  Rng fr(opt.seed, kStreamField);
  draw_earth(out->field, fr);
  char buf[96];
  std::snprintf(buf, sizeof buf, "work: %zu chores standing in %.0f s, then 10 m",
                plan.chores.size(), t - settle);
  out->description = buf;
  return true;
}

// ----- walk-work: each chore right after a walk ---------------------------------------------
// Work as it comes on a job: walk a few metres to it (3-12 m), stop, and begin the chore at once,
// 0-1.5 s after the last foot contact (as the last step settles: crouching to a hose, bending
// to a tool, sitting down on arrival); stand 0-2 s after it and walk on (to the next chore, or
// 3-8 m to the end). The chores are the work scenario's, 120 s x duration_scale in all.
bool build_walk_work(const ScenarioOptions& opt, ScenarioSetup* out, std::string* /*err*/) {
  WalkPlan& plan = out->plan;
  plan.speed_mps = speed_or(opt, 1.0);
  plan.initial_stand_s = opt.initial_standstill_s > 0.0 ? opt.initial_standstill_s : 6.0;
  plan.final_stand_s = 5.0;
  Rng r(opt.seed, kStreamChores);
  const double total = 120.0 * (opt.duration_scale > 0.0 ? opt.duration_scale : 1.0);
  Waypoint w;
  w.checkpoint = true;
  plan.waypoints.push_back(w);
  double work = 0.0;
  while (work < total) {
    Waypoint stop;
    stop.x = plan.waypoints.back().x + r.uniform(3.0, 12.0);
    stop.stop_s = 0.5;  // at least: the chore holds the stop (Walk::place_stop_chores)
    plan.waypoints.push_back(stop);
    StopChore sc;
    sc.waypoint = plan.waypoints.size() - 1;
    const auto kind = static_cast<Chore::Kind>(r.uniform_int(0, 6));
    sc.chore = draw_chore(kind, 0.0, r);
    sc.after_step_s = r.uniform(0.0, 1.5);
    sc.stand_after_s = r.uniform(0.0, 2.0);
    plan.stop_chores.push_back(sc);
    work += sc.chore.dur;
  }
  Waypoint end;
  end.x = plan.waypoints.back().x + r.uniform(3.0, 8.0);
  end.checkpoint = true;
  plan.waypoints.push_back(end);
  Rng fr(opt.seed, kStreamField);
  draw_earth(out->field, fr);
  char buf[112];
  std::snprintf(buf, sizeof buf, "walk-work: %zu chores, each just after a walk, along %.1f m",
                plan.stop_chores.size(), end.x);
  out->description = buf;
  return true;
}

// ----- uturn: the 10 m walk test (10 m, a U-turn, 10 m back) -------------------------------
// How people turn round in it (the turning literature's 180 deg turns of healthy adults: 2-5
// steps, 1.5-3 s, the steps before the turn slowing down and those after it speeding up): either
// a tight pivot-like turn, the waist on a path of radius 0.15-0.35 m in 2-4 steps, or a walking
// arc at 60-85 % of the cruise speed, of radius 0.4-1.0 m. The cadence stays within 85-100 % of the
// walker's. The walker comes back within +-10 deg of the way out (no line to walk on).
bool build_uturn(const ScenarioOptions& opt, ScenarioSetup* out, std::string* /*err*/) {
  Rng g(opt.seed, kStreamGeometry);
  WalkPlan& plan = out->plan;
  plan.speed_mps = speed_or(opt, 1.0);
  plan.initial_stand_s = opt.initial_standstill_s > 0.0 ? opt.initial_standstill_s : 5.0;
  plan.final_stand_s = 5.0;
  UTurnPlan& u = plan.uturn;
  u.on = true;
  u.leg_m = 10.0 * opt.duration_scale;
  const bool drawn_pivot = g.bernoulli(0.5);
  const bool pivot =
      opt.turn_style == TurnStyle::kDrawn ? drawn_pivot : opt.turn_style == TurnStyle::kPivot;
  const double side = g.bernoulli(0.5) ? 1.0 : -1.0;
  const double angle = g.uniform(170.0, 190.0) * kDegToRad;
  u.turn_rad = side * angle;
  const double pivot_radius = g.uniform(0.15, 0.35);
  u.cadence_ratio = g.uniform(0.85, 1.0);
  const double steps = g.uniform(2.0, 4.0);
  const double speed_ratio = g.uniform(0.6, 0.85);
  const double lateral_acc = g.uniform(0.6, 1.2);
  // A walking arc: the radius at which the turn's speed gives a mean lateral acceleration of
  // 0.6-1.2 m/s^2 (a slow walker turns tight, a brisk one wide), within 0.4-1.0 m.
  const double vt = speed_ratio * plan.speed_mps;
  const double radius = pivot ? pivot_radius : std::clamp(vt * vt / lateral_acc, 0.4, 1.0);
  u.turn_len_m = kPi * radius;
  u.turn_steps = pivot ? steps : 0.0;
  u.speed_ratio = speed_ratio;
  Waypoint a, b;
  a.checkpoint = true;
  b.checkpoint = true;
  b.y = 2.0 * radius * side;  // nominal: the path is Path::build_out_and_back
  plan.waypoints = {a, b};
  Rng fr(opt.seed, kStreamField);
  draw_earth(out->field, fr);
  if (opt.mag_disturbances)
    corridor_wall_dipoles(out->field, Vec2(-2.0, 0.0), Vec2(u.leg_m + 2.0, 0.0), 1.5, 0.25, 3.0,
                          15.0, fr);
  char buf[128];
  std::snprintf(buf, sizeof buf, "uturn: %.1f m, a %s turn of %.0f deg (radius %.2f m), back",
                u.leg_m, pivot ? "pivot" : "arc", u.turn_rad * kRadToDeg, radius);
  out->description = buf;
  return true;
}

bool build_custom(const ScenarioOptions& opt, ScenarioSetup* out, std::string* err) {
  if (opt.custom.size() < 2) {
    if (err) *err = "custom scenario: needs at least 2 waypoints";
    return false;
  }
  WalkPlan& plan = out->plan;
  plan.waypoints = opt.custom;
  plan.speed_mps = speed_or(opt, 1.0);
  plan.initial_stand_s = opt.initial_standstill_s > 0.0 ? opt.initial_standstill_s : 6.0;
  plan.final_stand_s = 5.0;
  Rng fr(opt.seed, kStreamField);
  draw_earth(out->field, fr);
  out->description = "custom path";
  return true;
}

}  // namespace

bool build_scenario(const ScenarioOptions& opt, ScenarioSetup* out, std::string* err) {
  *out = ScenarioSetup();
  if (!(opt.duration_scale > 0.0 && opt.duration_scale <= 20.0)) {
    if (err) *err = "duration scale must be in (0, 20]";
    return false;
  }
  bool ok = false;
  switch (opt.scenario) {
    case Scenario::kRingCorridor: ok = build_ring(opt, out, err); break;
    case Scenario::kOffice: ok = build_office(opt, out, err); break;
    case Scenario::kSteelBuilding: ok = build_steel(opt, out, err); break;
    case Scenario::kStraight30m: ok = build_straight(opt, out, err); break;
    case Scenario::kCustom: ok = build_custom(opt, out, err); break;
    case Scenario::kWork: ok = build_work(opt, out, err); break;
    case Scenario::kUturn: ok = build_uturn(opt, out, err); break;
    case Scenario::kWalkWork: ok = build_walk_work(opt, out, err); break;
  }
  if (!ok) return false;
  out->plan.start_walking = opt.start_walking;
  out->plan.corner_radius_m = opt.corner_radius_m;
  return true;
}

}  // namespace hips::sim
