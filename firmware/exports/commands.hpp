// Subcommands of the `hips` executable for the outputs (the lead's dispatcher calls them with
// argv[0] = the subcommand name). Exit status: 0 success, 1 unusable input or I/O failure
// (one-line reason on stderr), 2 bad arguments (usage on stderr).
//
//   hips export TRACK --origin LAT,LON[,ALT] --format geojson|gpx|csv [-o FILE]
//               [--start-time ISO8601] [--name NAME]
//   hips cot-send TRACK --origin LAT,LON[,ALT] --to HOST:PORT [--rate HZ] [--uid ID]
//               [--callsign NAME] [--type COT_TYPE] [--how HOW] [--stale SECONDS]
//               [--speedup X] [--ttl HOPS] [--start-time ISO8601] [--dry-run]
#pragma once

namespace hips::exports {

int cmd_export(int argc, char** argv);
int cmd_cot_send(int argc, char** argv);

}  // namespace hips::exports
