"""An exported track parses as RFC 7946 GeoJSON: types, [lon, lat] order and ranges, no crs."""
import json
import sys

doc = json.load(open(sys.argv[1]))
assert doc["type"] == "FeatureCollection", doc["type"]
assert "crs" not in doc, "RFC 7946 removed crs"
lines = [f for f in doc["features"] if f["geometry"]["type"] == "LineString"]
assert lines, "no LineString"
coords = lines[0]["geometry"]["coordinates"]
assert len(coords) > 100, len(coords)
lon0, lat0 = float(sys.argv[2]), float(sys.argv[3])
for c in coords:
    lon, lat = c[0], c[1]
    assert -180 <= lon <= 180 and -90 <= lat <= 90
    assert abs(lon - lon0) < 0.01 and abs(lat - lat0) < 0.01, (lon, lat)  # [lon, lat] order
for f in doc["features"]:
    assert f["type"] == "Feature" and "properties" in f
print(f"GeoJSON ok: {len(doc['features'])} features, {len(coords)} points")
