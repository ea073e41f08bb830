// Map formats of a track: GeoJSON (RFC 7946), GPX 1.1, and a geographic CSV. Positions go
// ENU -> ECEF -> WGS-84 geodetic around the site origin (exact, base/geodesy.hpp).
//
// Decisions the documents leave open:
// - GeoJSON: one LineString feature for the path plus one Point feature per track row. Every
//   row already is an event (start, step, tag, activity, end), so per-row points carry the
//   whole story without inventing a sampling rule. Coordinates are [lon, lat] (2-D: the ENU z of
//   an indoor track is a floor height, given in properties as alt_m instead).
// - Times: the track's clock is monotonic from any origin, so absolute times exist only when
//   the caller knows the UTC time of the first row (`start_unix_us`); without it GeoJSON and
//   CSV leave the time out and GPX writes <trkpt> without <time> (still valid GPX 1.1).
// - sigma_m is the circular 1-sigma error of (var_x, cov_xy, var_y) (uncertainty.hpp), the same
//   number the CoT feed sends as ce.
#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>

#include "firmware/exports/geodetic.hpp"
#include "firmware/exports/track.hpp"

namespace hips::exports {

struct MapExportOptions {
  bool has_start_time = false;
  int64_t start_unix_us = 0;  ///< UTC of the first row's t_us (when has_start_time)
  std::string name = "HIPS track";
};

enum class MapFormat { kGeoJson, kGpx, kCsv };
/// "geojson" | "gpx" | "csv"; false for anything else.
bool parse_map_format(const std::string& s, MapFormat& out);

/// Rows of a track that a writer may go through more than once (GeoJSON needs its bbox first):
/// an in-memory Track, or a file read again for each pass, so an export's memory does not grow
/// with the track.
class TrackRows {
 public:
  virtual ~TrackRows() = default;
  /// Calls fn for every row in order; false when the rows could not be read (again).
  virtual bool for_each(const std::function<void(const TrackRow&)>& fn) const = 0;
};

// The writers leave out a row that cannot be placed on Earth (a non-finite position or
// heading: the reader refuses those with file and line, so only a damaged Track has them).
// They return false when the rows could not be read or a line could not be formatted.
bool write_geojson(std::ostream& os, const TrackRows& rows, const EnuFrame& frame,
                   const MapExportOptions& opt);
bool write_gpx(std::ostream& os, const TrackRows& rows, const EnuFrame& frame,
               const MapExportOptions& opt);
bool write_geo_csv(std::ostream& os, const TrackRows& rows, const EnuFrame& frame,
                   const MapExportOptions& opt);
bool write_map(MapFormat f, std::ostream& os, const TrackRows& rows, const EnuFrame& frame,
               const MapExportOptions& opt);

bool write_geojson(std::ostream& os, const Track& track, const EnuFrame& frame,
                   const MapExportOptions& opt);
bool write_gpx(std::ostream& os, const Track& track, const EnuFrame& frame,
               const MapExportOptions& opt);
bool write_geo_csv(std::ostream& os, const Track& track, const EnuFrame& frame,
                   const MapExportOptions& opt);
bool write_map(MapFormat f, std::ostream& os, const Track& track, const EnuFrame& frame,
               const MapExportOptions& opt);

}  // namespace hips::exports
