#!/usr/bin/env python3
"""Writes the seed corpora fuzz/corpus/<target>/ from the spec examples and the real RFID byte
vectors of shared/rfid (vectors_thingmagic.md, vectors_second.md, bluetooth_ascii.md).
Run from anywhere: python3 fuzz/make_corpus.py. Deterministic; the output is committed."""
import os
import shutil

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
OUT = os.path.join(HERE, "corpus")


def hx(s):
    return bytes.fromhex(s.replace(" ", ""))


def put(target, name, data):
    d = os.path.join(OUT, target)
    os.makedirs(d, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


# --- stream codecs: byte 0 = split seed, then the stream ---------------------------------------
TM = {  # vectors_thingmagic.md sections 5a..5c (module -> host frames, plus host frames)
    "version": "ff1403000007102300010000032014100701070209000000105bd1",
    "boot": "ff1404000007102300010000032014100701070209000000105251",
    "region_ok": "ff00970000779e",
    "get_protocol": "ff0263000000002143",
    "read_power": "ff076200000108fc08fc03e87ac9",
    "antenna": "ff03610000010100215b",
    "read_single": "ff0e210000e200322fe20df9311328b7e3d100aad0",
    "read_single_none": "ff00210400b483",
    "start_ack": "FF 04 2F 00 00 01 22 00 00 6D C3",
    "autonomous": "FF 02 9D 00 00 02 01 DB 11",
    "stop_after_n": "FF 07 22 00 00 01 00 40 00 00 00 05 26 93",
    "tag_record": "FF 28 22 00 00 10 00 1B 01 FF 01 01 C4 11 0E 16 40 00 00 01 27 00 00 05 00 00 0F 00 80 30 00 00 00 00 00 00 00 00 00 00 00 15 45 E9 4A 56 1D",
    "tag_xpc_no_epc": "FF 1C 22 00 00 10 00 1B 01 FF 01 01 D9 22 0D C6 5E 00 00 00 14 00 B1 05 00 00 00 00 20 02 18 17 AB 13 36",
    "version_new": "ff 14 03 00 00 23 01 06 00 38 00 02 01 20 24 09 13 02 01 06 08 00 00 00 10 cb 65",
    "bad_crc_region": "FF 01 97 02 4B BE",
    "start_cmd": "FF 10 2F 00 00 01 22 00 00 05 07 22 10 00 1B 03 E8 01 FF DD 2B",
}
R2000 = {  # vectors_second.md section 4
    "fw": "A0 05 01 72 01 09 DE",
    "ant_ok": "A0 04 01 74 10 D7",
    "tag1": "A0 13 01 89 04 30 00 E2 00 30 16 66 13 01 21 15 50 74 EF 45 BF",
    "end_bad_check": "A0 0A 01 89 00 00 1D 00 00 00 01 BC",
    "tag2": "A0 13 01 89 8C 30 00 30 08 33 B2 DD D9 01 40 00 00 00 01 37 BB",
    "tag3": "A0 13 01 89 74 30 00 E2 00 40 74 85 0A 01 03 16 30 70 E1 36 29",
    "tag4": "A0 13 01 89 D4 30 00 E2 00 40 74 85 0A 01 03 16 90 67 DD 2F 7D",
    "end": "A0 0A 01 89 00 00 11 00 00 00 05 B6",
    "session_tag": "A0 13 01 8B 10 30 00 30 09 66 37 81 DB 02 97 48 76 FC 6A 67 2B",
    "session_end": "A0 0A 01 8B 00 00 19 00 00 00 01 B0",
    "read_reply": "A0 21 01 81 00 01 18 30 00 30 39 60 62 C3 95 0D 40 00 11 B8 97 CD 0B E2 80 68 90 20 00 50 01 08 0B 01 8D",
    "get_power": "A0 04 01 77 17 CD",
}
CHAFON = {  # vectors_second.md appendix A
    "tag288": "15 00 01 03 01 01 0C E2 80 68 94 00 00 50 0A 9D 22 98 C6 48 25 7E",
    "tag4byte": "0D 00 01 03 01 01 04 11 10 01 BA 46 5D 27",
    "style18": "13000103010c0000000000000000000003133f39",
    "ant3": "1500010304010c49440000000000000a0003346425c0",
    "no_tags": "0700010101001e4b",
    "reader_info_cmd": "04 FF 21 19 95",
}
TSL = [  # bluetooth_ascii.md
    "CS: .iv -r on\r\nEP: 000000000000000000001242\r\nRI: -61\r\nEP: 3034257BF7194E4000001A85\r\nOK:\r\n",
    "CS: .iv\r\nEP: 000000000000000000001242\r\nRI: -61\r\nOK:\r\n\r\n",
    "CS: .iv -n -r on -o 20\r\nOK:\r\n",
    "ER: 005\r\nME: No transponder found\r\n",
    "BP: 87\r\nSW: on\r\nEP: E2801160600002040000ABCD\nRI: -45\nOK:\n",
]


def stream_seeds():
    for name, h in TM.items():
        put("thingmagic", name, b"\x00" + hx(h))
    put("thingmagic", "session", b"\x07" + b"".join(hx(TM[k]) for k in
        ["version", "start_ack", "tag_record", "tag_xpc_no_epc", "stop_after_n"]) + b"\x12\xff\x00")
    put("thingmagic", "garbage_between", b"\x2a" + b"\x55\xff\x01" + hx(TM["tag_record"]) +
        b"\x00\xff" + hx(TM["read_single"]))
    for name, h in R2000.items():
        put("r2000", name, b"\x00" + hx(h))
    put("r2000", "round", b"\x05" + b"".join(hx(R2000[k]) for k in ["tag1", "tag2", "tag3", "end"]))
    for name, h in CHAFON.items():
        put("chafon", name, b"\x00" + hx(h))
    put("chafon", "two_frames", b"\x09" + hx(CHAFON["tag288"]) + hx(CHAFON["no_tags"]))
    for i, t in enumerate(TSL):
        put("tsl", "lines%d" % i, bytes([i * 37 % 256]) + t.encode())
    # HID (appendix B): byte 0 flags, then {len, report} pairs.
    inv = bytes([0x06, 0x02, 0x55, 0x00, 0x02]) + bytes(59)
    epc1 = hx("E200001D8912016923107F66")
    rec = bytes([len(epc1) + 1, 0x01]) + epc1
    msg = bytes([0x02, 0x55, 0x91, 0x00, 0x00, 0x00, 0x01]) + rec
    tagrep = bytes([len(msg)]) + msg
    tagrep = tagrep + bytes(64 - len(tagrep))
    put("hid", "inventory_then_tag", b"\x00" + bytes([64]) + inv + bytes([64]) + tagrep)
    put("hid", "short_reports", b"\x01" + bytes([5]) + inv[:5] + bytes([3]) + b"\x3f\x02\x55")


# --- recording ----------------------------------------------------------------------------------
SPEC_REC = """# hips-recording 1
# device: <free text>
# mount: waist, sensor x forward, z up when standing
t_us,kind,v1,v2,v3
8816,acc,-0.51701,0.40159,9.77333
8816,gyr,0.014733,0.005422,-0.011318
9732,mag,3.951,26.461,-39.451
250000,tag,E200000000C0000000000001,-52.5,1
301000,evt,checkpoint-3,,
"""


def recording_seeds():
    put("recording", "spec", SPEC_REC)
    put("recording", "damaged", SPEC_REC.replace("9732,mag", "97x2,mag") +
        "300000,acc,nan,0,9.8\n299000,acc,0,0,9.8\n400000,foo,1,2,3\n400000,acc,0,0,9.8\n400000,gy")
    put("recording", "no_header", "8816,acc,-0.51701,0.40159,9.77333\n8816,gyr,0,0,0\n")
    put("recording", "acc_only", "# hips-recording 1\nt_us,kind,v1,v2,v3\n" +
        "".join("%d,acc,0.01,-0.02,9.80665\n" % (10000 * i) for i in range(20)))
    # The first second of the bundled simulated recording (a real row mix at 104/80 Hz).
    src = os.path.join(ROOT, "data", "bundled", "recording.csv")
    if os.path.exists(src):
        with open(src) as f:
            lines = f.readlines()
        head = [l for l in lines if l.startswith("#") or l.startswith("t_us")]
        rows = [l for l in lines if not (l.startswith("#") or l.startswith("t_us"))]
        put("recording", "bundled_1s", "".join(head + rows[:260]))
        put("replay", "bundled_3s", "".join(head + rows[:800]))
        put("replay_track", "bundled_3s", "".join(head + rows[:800]))
    put("replay", "spec", SPEC_REC)
    put("replay_track", "spec", SPEC_REC)
    still = ("# hips-recording 1\n# step-k: 0.45\n# declination-deg: 3\n"
             "# mount-rpy-deg: 0,0,90\nt_us,kind,v1,v2,v3\n" +
             "".join("%d,acc,0.01,-0.02,9.80665\n%d,gyr,0.001,0,0\n%d,mag,20,0,-40\n" % (t, t, t)
                     for t in range(0, 2000000, 10000)))
    put("replay", "still", still)
    put("replay_track", "still", still)


TAGS = """epc,x,y,z,facing_deg,range_m,accuracy_m
E200000000C0000000000001,-1.25,-1.25,1.0,45,2.5,
"""
CONFIG = """# HIPS unit configuration
[walker]
step_k = 0.47
activity_threshold = 0.03

[estimator]
attitude = "ekf"
use_magnetometer = true

[mount]
rpy_deg = [0.0, 5.0, 90.0]

[site]
declination_deg = 2.5
tags = "tags.csv"

[device]
imu_bus = "/dev/spidev0.0"
"""


def text_seeds():
    put("tag_map", "spec", TAGS)
    put("tag_map", "geodetic", "# origin: 48.8583701,2.2944813,35\n"
        "epc,lat_deg,lon_deg,alt_m,facing_deg,range_m,accuracy_m\n"
        "E2000000000000000000000A,48.85840,2.29450,36,90,3,0.5\n"
        "E2000000000000000000000B,48.85830,2.29440,36,,2.0,\n")
    put("tag_map", "bad_rows", TAGS + "E20000000000000000000002,x,1,1,0,2.5,\nZZ,1,1,1,0,2,\n"
        "E200000000C0000000000001,0,0,0,0,1,\n")
    src = os.path.join(ROOT, "data", "bundled", "tags.csv")
    if os.path.exists(src):
        shutil.copyfile(src, os.path.join(OUT, "tag_map", "bundled"))
    put("config", "full", CONFIG)
    put("config", "minimal", "[walker]\nstep_k = 0.5\n")
    put("config", "bad_key", "[walker]\nstep_kk = 0.5\n")
    put("config", "complementary", "[estimator]\nattitude = \"complementary\"\n[unit]\n"
        "calibration = \"/etc/hips/calib.toml\"\n")
    doc = os.path.join(ROOT, "docs", "calibration.md")
    if os.path.exists(doc):
        text = open(doc).read()
        start = text.find("```toml\n")
        end = text.find("```", start + 8)
        if start >= 0 and end > start:
            put("calibration", "docs_example", text[start + 8:end])
    put("calibration", "walker_only", "[hips-calibration]\nversion = 1\n[walker]\nstep_k = 0.47\n")
    put("calibration", "version2", "[hips-calibration]\nversion = 2\n")


def state_seeds():
    # The state file of a unit (firmware/device/state_file.hpp), and one at the physical limits
    # with a BOM and CRLF line ends.
    put("state_pose", "resume", "hips-state 1\nunit=u1\nwall_ns=1699999990000000000\n"
        "t_us=987654321\nx=12.5\ny=-3.25\nheading_deg=91.5\nheading_valid=1\nsigma_m=0.8\n"
        "steps=311\nrecording=/var/lib/hips/u1-0001.csv\n")
    put("state_pose", "limits_bom_crlf", "\ufeffhips-state 1\r\nunit=u1\r\n"
        "wall_ns=-9223372036854775808\r\nt_us=0\r\nx=1e5\r\ny=-1e5\r\nheading_deg=-360\r\n"
        "heading_valid=0\r\nsigma_m=10000\r\nsteps=0\r\nrecording=\r\n")


if __name__ == "__main__":
    if os.path.isdir(OUT):
        shutil.rmtree(OUT)
    stream_seeds()
    recording_seeds()
    text_seeds()
    state_seeds()
    for t in sorted(os.listdir(OUT)):
        print(t, len(os.listdir(os.path.join(OUT, t))))
