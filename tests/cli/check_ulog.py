"""Reads a `hips replay --ulog-out` file with pyulog (an independent ULog reader) and checks it."""
import math
import sys

from pyulog import ULog

ulog = ULog(sys.argv[1])
# The software version, as `hips --version` prints it ("hips <version>").
ver_sw = ulog.msg_info_dict.get("ver_sw")
assert f"hips {ver_sw}" == sys.argv[2], f"ver_sw {ver_sw!r}, hips --version {sys.argv[2]!r}"
states = [d for d in ulog.data_list if d.name == "hips_estimator_state"]
assert states, "no hips_estimator_state messages"
d = states[0].data
n = len(d["timestamp"])
assert n > 1000, f"only {n} rows"
assert all(b >= a for a, b in zip(d["timestamp"], d["timestamp"][1:])), "time goes back"
for i in range(0, n, max(1, n // 50)):
    q = [d[f"q[{k}]"][i] for k in range(4)]
    assert abs(math.sqrt(sum(c * c for c in q)) - 1.0) < 1e-3, f"row {i}: |q| = {q}"
assert d["steps"][-1] > 100, f"steps {d['steps'][-1]}"
print(f"pyulog read {n} estimator states, final steps {d['steps'][-1]}")
