"""Scenarios from Python: defaults, dicts (nested or dotted keys), TOML files; refused as the command line refuses."""
import os
import unittest

import modloco
from helpers import cli, scratch, write


class ScenarioTest(unittest.TestCase):
    def test_version_is_the_projects(self):
        self.assertEqual(modloco.__version__, cli("--version").stdout.split()[-1])

    def test_defaults_are_the_command_lines(self):
        self.assertEqual(modloco.Scenario().to_toml(), cli("config", "--dump").stdout)

    def test_nested_and_dotted_keys_are_the_same(self):
        a = modloco.Scenario({"dock": {"l_max_cm": 0.6}, "assembly": {"modules": 12, "seed": 3}})
        b = modloco.Scenario.from_dict({"dock.l_max_cm": 0.6, "assembly.modules": 12, "assembly.seed": 3})
        self.assertEqual(a.config_hash(), b.config_hash())
        self.assertEqual(a["dock.l_max_cm"], 0.6)
        self.assertIsInstance(a["assembly.modules"], int)
        self.assertEqual(a.get("assembly.modules"), 12)
        self.assertEqual(a, b)
        self.assertNotEqual(a, modloco.Scenario())

    def test_same_hash_as_the_command_line_with_the_same_set(self):
        s = modloco.Scenario({"dock.l_max_cm": 0.6, "world.arena_radius": 0.5})
        dump = cli("config", "--dump", "--set", "dock.l_max_cm=0.6", "--set", "world.arena_radius=0.5").stdout
        self.assertEqual(s.to_toml(), dump)

    def test_a_float_round_trips_exactly(self):
        s = modloco.Scenario({"dock.l_max_cm": 0.1 + 0.2})
        self.assertEqual(s["dock.l_max_cm"], 0.1 + 0.2)

    def test_every_key_is_in_to_dict_and_parameters(self):
        keys = [p["key"] for p in modloco.parameters()]
        self.assertEqual(list(modloco.Scenario().to_dict().keys()), keys)
        self.assertIn("dock.l_max_cm", keys)

    def _cli_message(self, key, value):
        r = cli("config", "--dump", "--set", f"{key}={value}", check=False)
        self.assertEqual(r.returncode, 2)
        # "modloco: --set: KEY: problem" -> "KEY: problem"
        return r.stderr.strip().split(": ", 2)[2]

    def test_unknown_key_raises_naming_it_with_the_clis_message(self):
        with self.assertRaises(modloco.ConfigError) as c:
            modloco.Scenario({"dock": {"l_max": 0.6}})
        self.assertIsInstance(c.exception, ValueError)
        self.assertEqual(c.exception.key, "dock.l_max")
        self.assertEqual(str(c.exception), "dict: " + self._cli_message("dock.l_max", "0.6"))

    def test_value_out_of_range_raises_naming_the_key(self):
        with self.assertRaises(modloco.ConfigError) as c:
            modloco.Scenario({"assembly.modules": 0})
        self.assertEqual(c.exception.key, "assembly.modules")
        self.assertEqual(str(c.exception), "dict: " + self._cli_message("assembly.modules", "0"))
        with self.assertRaises(modloco.ConfigError) as c:
            modloco.Scenario({"assembly.modules": 1.5})
        self.assertEqual(str(c.exception), "dict: " + self._cli_message("assembly.modules", "1.5"))

    def test_a_value_of_another_type_is_refused(self):
        with self.assertRaises(modloco.ConfigError) as c:
            modloco.Scenario({"assembly.modules": [1, 2]})
        self.assertEqual(c.exception.key, "assembly.modules")
        s = modloco.Scenario()
        with self.assertRaises(ValueError):
            s["no.such"] = 1

    def test_toml_file_with_overrides_and_its_errors(self):
        d = scratch("scenario_toml")
        good = write(os.path.join(d, "good.toml"), "[dock]\nl_max_cm = 0.6\n[assembly]\nmodules = 8\n")
        s = modloco.Scenario.from_toml(good, {"assembly.seed": 4})
        self.assertEqual((s["dock.l_max_cm"], s["assembly.modules"], s["assembly.seed"]), (0.6, 8, 4))
        self.assertEqual(s.to_toml(), cli("config", "--dump", "--config", good, "--set", "assembly.seed=4").stdout)
        bad = write(os.path.join(d, "bad.toml"), "[dock]\nl_max_cm = 0.6\nfoo = 1\n")
        with self.assertRaises(modloco.ConfigError) as c:
            modloco.Scenario.from_toml(bad)
        self.assertEqual((c.exception.file, c.exception.line, c.exception.key), (bad, 3, "dock.foo"))
        r = cli("config", "--dump", "--config", bad, check=False)
        self.assertEqual("modloco: " + str(c.exception), r.stderr.strip())


if __name__ == "__main__":
    unittest.main()
