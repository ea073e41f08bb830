"""Unit tests of check_layers.py on a small tree: what it accepts, what it reports."""
import os
import tempfile
import unittest

import check_layers as cl

DESIGN = """# Design

## Layers — every folder, and what it may use
| folder | may use (besides itself) | why |
|---|---|---|
| `base` | — | bottom |
| `hal` | `base` | interfaces |
| `app` | `base` `hal` | top |
| `tests` | any | |

## Next section
| `ignored` | `base` | not part of the table |
"""


class CheckLayersTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.root = self.tmp.name
        self.write("docs/design.md", DESIGN)
        self.write("base/types.hpp", "#pragma once\n#include <cstdint>\n")
        self.write("hal/bus.hpp", '#include "base/types.hpp"\n#include "bus_impl.hpp"\n')
        self.write("hal/bus_impl.hpp", "#pragma once\n")
        self.write("app/main.cpp", '#include "hal/bus.hpp"\n#include "base/types.hpp"\n')
        self.write("tests/t.cpp", '#include "app/main.cpp"\n')
        self.write("base/CMakeLists.txt", "add_library(x_base types.cpp)\n")
        self.write("hal/CMakeLists.txt",
                   "add_library(x_hal INTERFACE)\ntarget_link_libraries(x_hal INTERFACE x_base)\n")

    def tearDown(self):
        self.tmp.cleanup()

    def write(self, rel, text):
        path = os.path.join(self.root, rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)

    def problems(self):
        table = cl.read_table(os.path.join(self.root, "docs", "design.md"))
        return cl.check_includes(self.root, table) + cl.check_links(self.root, table)

    def test_the_table_is_read_from_its_section_only(self):
        table = cl.read_table(os.path.join(self.root, "docs", "design.md"))
        self.assertEqual(set(table), {"base", "hal", "app", "tests"})
        self.assertEqual(table["app"], {"base", "hal"})
        self.assertEqual(table["tests"], {"base", "hal", "app"})

    def test_downward_and_own_includes_pass(self):
        self.assertEqual(self.problems(), [])

    def test_an_upward_include_is_reported_with_its_place(self):
        self.write("hal/bus.hpp", '#include "base/types.hpp"\n#include "app/main.cpp"\n')
        self.assertEqual(len(self.problems()), 1)
        self.assertTrue(self.problems()[0].startswith("hal/bus.hpp:2: includes app/main.cpp"))

    def test_an_include_of_tests_from_the_code_is_reported(self):
        self.write("app/main.cpp", '#include "tests/t.cpp"\n')
        self.assertEqual(len(self.problems()), 1)

    def test_an_upward_link_is_reported(self):
        self.write("app/CMakeLists.txt", "add_library(x_app main.cpp)\n")
        self.write("base/CMakeLists.txt",
                   "add_library(x_base types.cpp)\ntarget_link_libraries(x_base PUBLIC x_app)\n")
        problems = self.problems()
        self.assertEqual(len(problems), 1)
        self.assertIn("x_base links x_app", problems[0])

    def test_a_row_naming_an_unknown_folder_is_refused(self):
        self.write("docs/design.md", DESIGN.replace("`base` `hal` | top", "`base` `gui` | top"))
        with self.assertRaises(SystemExit):
            self.problems()


if __name__ == "__main__":
    unittest.main()
