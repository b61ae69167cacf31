"""The experiments from Python give what the command line gives: the same files, the same numbers."""
import json
import os
import unittest

import numpy as np

import modloco
from helpers import cli, read, scratch, write

SMALL = {"assembly.modules": 5, "assembly.time": 3.0, "assembly.seed": 11, "world.arena_radius": 0.2}
SHORT_GAIT = {"locomotion.settle": 0.5, "locomotion.transition": 0.5, "locomotion.eval_time": 1.0}


def sets(d):
    return [a for k, v in d.items() for a in ("--set", f"{k}={v}")]


class AssembleTest(unittest.TestCase):
    def test_same_files_as_modloco_assemble(self):
        py_out, cli_out = scratch("assemble_py"), scratch("assemble_cli")
        r = modloco.assemble(SMALL, out=py_out, plot=False)
        cli("assemble", *sets(SMALL), "--no-plot", "--out", cli_out)
        for name in ("metrics.json", "metrics.csv", "world.json"):
            self.assertEqual(read(os.path.join(py_out, name)), read(os.path.join(cli_out, name)), name)
        with open(os.path.join(cli_out, "metrics.json")) as f:
            cli_metrics = json.load(f)
        self.assertEqual(r["metrics"]["docks"], cli_metrics["docks"])
        np.testing.assert_array_equal(r["metrics"]["series"]["components"], cli_metrics["series"]["components"])
        # without a folder: the same numbers, and the World to read
        mem = modloco.assemble(SMALL)
        series = mem["metrics"].pop("series")
        cli_series = cli_metrics.pop("series")
        self.assertEqual(mem["metrics"], cli_metrics)
        for k, v in cli_series.items():
            np.testing.assert_array_equal(series[k], v)
        self.assertEqual(mem["world"].module_count, SMALL["assembly.modules"])
        self.assertEqual(mem["world"].metrics()["docks"], cli_metrics["docks"])

    def test_continue_a_world_as_load_does(self):
        first, py_out, cli_out = scratch("assemble_first"), scratch("assemble_load_py"), scratch("assemble_load_cli")
        modloco.assemble(SMALL, out=first, plot=False)
        world = os.path.join(first, "world.json")
        more = dict(SMALL, **{"assembly.time": 1.0})
        modloco.assemble(more, out=py_out, load=world, plot=False)
        cli("assemble", *sets(more), "--no-plot", "--load", world, "--out", cli_out)
        self.assertEqual(read(os.path.join(py_out, "world.json")), read(os.path.join(cli_out, "world.json")))

    def test_bad_output_folder_writes_nothing(self):
        d = scratch("assemble_bad_out")
        blocker = write(os.path.join(d, "file"), "x")
        with self.assertRaises(modloco.OutputDirError):
            modloco.assemble(SMALL, out=os.path.join(blocker, "sub"), plot=False)


    def test_an_exception_in_progress_stops_the_run_and_writes_nothing(self):
        # the path Ctrl-C takes: KeyboardInterrupt raised at a progress call
        out = scratch("assemble_interrupted")
        seen = []

        def progress(fraction, time, until, docks):
            seen.append(time)
            if len(seen) == 3:
                raise KeyboardInterrupt

        with self.assertRaises(KeyboardInterrupt):
            modloco.assemble(SMALL, out=out, plot=False, progress=progress)
        self.assertEqual(len(seen), 3)
        self.assertEqual(os.listdir(out), [])


class GaitTest(unittest.TestCase):
    def test_evaluate_a_shipped_gait_with_every_check(self):
        e = modloco.evaluate("chain4-network-1m", overrides=SHORT_GAIT)
        text = cli("evaluate", "--params", os.path.join(modloco._DATA, "gaits", "chain4-network-1m.json"),
                   "--group", os.path.join(modloco._DATA, "groups", "chain4.json"), *sets(SHORT_GAIT),
                   check=False).stdout
        self.assertIn(f"distance {e['distance']:.6f}", text)
        self.assertEqual(e["accepted"], text.strip().endswith("accepted"))
        for k in ("max_rise", "max_vertical_speed", "max_airborne", "max_depth", "max_joint_excess", "max_dock_gap",
                  "solver_messages", "finer_runs", "pretest_peak", "reason"):
            self.assertIn(k, e)
        self.assertEqual(e["scenario"]["locomotion.eval_time"], 1.0)
        with self.assertRaises(modloco.ConfigError) as c:
            modloco.evaluate("chain4-network-1m", overrides={"locomotion.eval_tim": 1})
        self.assertEqual(c.exception.key, "locomotion.eval_tim")

    def test_optimise_as_the_command_line(self):
        py_out, cli_out = scratch("optimise_py"), scratch("optimise_cli")
        r = modloco.optimise("chain4", py_out, scenario=SHORT_GAIT, algo="random", budget="8s", seed=5,
                             options={"batch": 2})
        cli("optimise", "--group", os.path.join(modloco._DATA, "groups", "chain4.json"), *sets(SHORT_GAIT),
            "--algo", "random", "--budget", "8s", "--seed", "5", "--option", "batch=2", "--out", cli_out)
        for name in ("best.json", "log.csv"):
            self.assertEqual(read(os.path.join(py_out, name)), read(os.path.join(cli_out, name)), name)
        self.assertEqual(r["status"], "complete")
        self.assertEqual(list(r["best_genes"]), r["best_json"]["genes"])
        self.assertEqual(r["best"]["fitness"], r["best_json"]["fitness"])
        np.testing.assert_array_equal(r["log"]["evaluations"][:2], [1, 3])
        with self.assertRaises(modloco.ConfigError):
            modloco.optimise("chain4", scratch("optimise_bad"), algo="sa", budget="-3s")

    def test_learn_a_little(self):
        out = scratch("learn_py")
        seen = []
        r = modloco.learn("chain4", out, scenario=SHORT_GAIT, method="spsa", time=6, seed=2, window=1.0,
                          progress=lambda step: seen.append(step["window"]))
        self.assertTrue(r["finished"])
        self.assertEqual(seen, list(range(r["windows"])))
        self.assertEqual(len(r["best_genes"]), 24)
        cli_out = scratch("learn_cli")
        cli("learn", "--group", os.path.join(modloco._DATA, "groups", "chain4.json"), *sets(SHORT_GAIT),
            "--method", "spsa", "--time", "6s", "--seed", "2", "--window", "1", "--out", cli_out)
        for name in ("best.json", "final.json", "log.csv"):
            self.assertEqual(read(os.path.join(out, name)), read(os.path.join(cli_out, name)), name)
        np.testing.assert_array_equal(r["log"]["window"], np.arange(r["windows"]))

    def test_learn_remeasures_and_restarts_as_the_command_line(self):
        out = scratch("learn_py_rr")
        r = modloco.learn("chain4", out, scenario=SHORT_GAIT, method="random", time=8, seed=3, window=1.0,
                          remeasure=2, restart=2, start_amplitude=0.2)
        self.assertIn(b"again", read(os.path.join(out, "log.csv")))
        cli_out = scratch("learn_cli_rr")
        cli("learn", "--group", os.path.join(modloco._DATA, "groups", "chain4.json"), *sets(SHORT_GAIT),
            "--method", "random", "--time", "8s", "--seed", "3", "--window", "1", "--remeasure", "2",
            "--restart", "2", "--start-amplitude", "0.2", "--out", cli_out)
        for name in ("final.json", "log.csv"):
            self.assertEqual(read(os.path.join(out, name)), read(os.path.join(cli_out, name)), name)
        self.assertTrue(r["finished"])
        with self.assertRaises(modloco.ConfigError):
            modloco.learn("chain4", scratch("learn_py_bad"), scenario=SHORT_GAIT, method="spsa", time=2,
                          remeasure=2)

    def test_a_moving_group_runs_its_oscillators_in_cpp(self):
        g = modloco.MovingGroup(os.path.join(modloco._DATA, "groups", "chain4.json"), SHORT_GAIT)
        w = g.run_window([0.5] * g.genes, window=1.0)
        self.assertIn("reward", w)
        self.assertGreater(g.world.time, 1.0)


class GaitsTest(unittest.TestCase):
    def test_transitions_without_files(self):
        tiny = {"gaits.trials": 1, "gaits.drift_time": 0.0, "gaits.demo_segment": 1.0, "gaits.improved_gain": 0.0,
                "gaits.improved_control": 0.0, "gaits.seed": 3}
        r = modloco.gaits(tiny, threads=1)
        out = scratch("gaits_cli")
        cli("gaits", *sets(tiny), "--no-plot", "--out", out, check=False)
        with open(os.path.join(out, "transitions.json")) as f:
            self.assertEqual(r["transitions"], json.load(f))


class SweepTest(unittest.TestCase):
    def test_sweep_rows(self):
        d = scratch("sweep_py")
        config = write(os.path.join(d, "s.toml"),
                       '[sweep]\ncommand = "assemble"\nseed = 7\nrepetitions = 1\n[base]\nassembly.modules = 4\n'
                       "assembly.time = 1.0\nworld.arena_radius = 0.2\n[vary]\ndock.l_max_cm = [0.2, 1.0]\n")
        out = os.path.join(d, "out")
        r = modloco.sweep(config, out, jobs=1, plot=False)
        self.assertEqual((r["runs"], r["done"], r["lost"]), (2, 2, 0))
        self.assertEqual([row["run"] for row in r["rows"]], [0, 1])
        self.assertEqual(modloco.read_sweep(out), r["rows"])
        again = modloco.sweep(config, out, jobs=1, plot=False)
        self.assertEqual((again["already"], again["done"]), (2, 0))
        cli_out = os.path.join(d, "cli")
        cli("sweep", "--config", config, "--out", cli_out, "--jobs", "1", "--no-plot")
        self.assertEqual(read(os.path.join(out, "aggregate.csv")), read(os.path.join(cli_out, "aggregate.csv")))


if __name__ == "__main__":
    unittest.main()
