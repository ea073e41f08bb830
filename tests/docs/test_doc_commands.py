"""Unit tests of run_doc_commands.py: which code blocks are commands, what is skipped, and that
commands run verbatim with a block's shell state and per-command exit codes."""
import os
import tempfile
import unittest

import run_doc_commands as rdc

README = """# Title

```sh
tools/quickstart.sh   # builds
tools/test.sh
```

```
hips replay RECORDING [--tags TAGS]
```

```
/usr/bin/python3 tools/plot/hips_plot.py TRACK [TRACK ...]
```

```
replay (parse + estimate + track): 0.278 s wall
```

```toml
[mount]
```

```
B=build/release/tools
$B/hips-sim ring \\
    --out /tmp/x
```
"""

DOC = """```
sudo apt-get install libgpiod2
tools/datasets/broad_import.py shared/data/broad/a.hdf5 /tmp/b07
```
"""


class Extraction(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        root = self.dir.name
        os.makedirs(os.path.join(root, "docs"))
        with open(os.path.join(root, "README.md"), "w", encoding="utf-8") as f:
            f.write(README)
        with open(os.path.join(root, "docs", "a.md"), "w", encoding="utf-8") as f:
            f.write(DOC)
        self.blocks = rdc.collect(root)

    def tearDown(self):
        self.dir.cleanup()

    def commands(self):
        return [(doc, c) for doc, _, cmds in self.blocks for _, c in cmds]

    def test_command_blocks_and_not_synopses_output_or_files(self):
        texts = [c for _, c in self.commands()]
        self.assertIn("tools/quickstart.sh   # builds", texts)
        self.assertIn("B=build/release/tools", texts)
        self.assertFalse(any(t.startswith("hips replay RECORDING") for t in texts))
        self.assertFalse(any("hips_plot.py TRACK" in t for t in texts))
        self.assertFalse(any(t.startswith("replay (parse") or t == "[mount]" for t in texts))

    def test_continuation_lines_are_joined(self):
        texts = [c for _, c in self.commands()]
        self.assertIn("$B/hips-sim ring      --out /tmp/x", texts)

    def test_skips_name_their_reason(self):
        reasons = {c: rdc.skip_reason(c) for _, c in self.commands()}
        self.assertIn("this test included", reasons["tools/test.sh"])
        self.assertIn("hardware", reasons["sudo apt-get install libgpiod2"])
        self.assertIn("shared/data", reasons[
            "tools/datasets/broad_import.py shared/data/broad/a.hdf5 /tmp/b07"])
        self.assertIsNone(reasons["tools/quickstart.sh   # builds"])


class Running(unittest.TestCase):
    def test_state_carries_within_a_block_and_each_exit_code_is_kept(self):
        with tempfile.TemporaryDirectory() as d:
            cmds = [(1, "K=$(echo 42)"), (2, "test \"$K\" = 42"), (3, "false"), (4, "true")]
            got = rdc.run_block("x.md", cmds, d, d, timeout=60)
        self.assertEqual([rc for _, _, rc in got], [0, 0, 1, 0])


if __name__ == "__main__":
    unittest.main()
