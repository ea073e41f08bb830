"""Cross-check of the ULog writer with pyulog (PX4's own parser): writes the sample with the
C++ helper and reads it back. Run through run_with_python.sh, which skips when pyulog is absent."""
import math
import subprocess
import sys

from pyulog import ULog


def main():
    writer, out = sys.argv[1], sys.argv[2]
    subprocess.run([writer, out], check=True)
    log = ULog(out)
    assert not log.file_corruption, "pyulog reports corruption"
    assert log.start_timestamp == 5_000_000, log.start_timestamp
    assert log.msg_info_dict["sys_name"] == "HIPS", log.msg_info_dict
    assert log.msg_info_dict["ver_sw"] == "test-1234"
    assert abs(log.initial_parameters["HIPS_STEP_K"] - 0.48) < 1e-6
    (d,) = [x for x in log.data_list if x.name == "hips_estimator_state"]
    ts = d.data["timestamp"]
    assert len(ts) == 300, len(ts)
    assert ts[0] == 5_000_000 and ts[-1] == 5_000_000 + 299 * 10_000
    for i in (0, 1, 150, 299):
        a = 0.01 * i
        assert abs(d.data["q[0]"][i] - math.cos(0.5 * a)) < 1e-6
        assert abs(d.data["q[3]"][i] - math.sin(0.5 * a)) < 1e-6
        assert abs(d.data["pos[0]"][i] - 0.05 * i) < 1e-5
        assert abs(d.data["pos_cov[2]"][i] - 0.02 * i) < 1e-5
        assert d.data["steps"][i] == i // 60
        assert d.data["activity"][i] == (1 if i < 100 else 2)
    msgs = [m.message for m in log.logged_messages]
    assert msgs == ["tag E200 corrected"], msgs
    print("pyulog: %d rows of hips_estimator_state, fields %d: OK" % (len(ts), len(d.field_data)))


if __name__ == "__main__":
    main()
