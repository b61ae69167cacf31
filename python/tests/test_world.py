"""A World from Python: modules, docks, steps; bodies, joints, observations and the dock graph as numpy arrays;
world files saved and loaded."""
import os
import unittest

import numpy as np

import modloco
from modloco import Face, Mode, Part
from helpers import read, scratch, write


def chain(legs=False, mode=Mode.external):
    s = modloco.Scenario({"dock.enabled": False})
    w = modloco.World(s)
    for i in range(3):
        w.add_module(0.07 * i, 0, 0, legs=legs, mode=mode)
    w.attach(0, Face.short_front, 1, Face.long_rear)
    w.attach(1, Face.short_front, 2, Face.long_rear)
    return w


class WorldTest(unittest.TestCase):
    def test_step_and_time(self):
        w = chain()
        self.assertEqual((w.module_count, w.steps, w.time), (3, 0, 0.0))
        w.step(250)
        self.assertEqual(w.steps, 250)
        self.assertAlmostEqual(w.time, 250 * w.dt, places=12)
        w.advance_to(0.5)
        self.assertGreaterEqual(w.time, 0.5)
        self.assertFalse(w.exploded)

    def test_bodies_as_arrays(self):
        w = chain(legs=False)
        w.add_module(0.0, 0.2, 0.0, legs=True)
        w.step(10)
        b = w.bodies()
        self.assertEqual(b["position"].shape, (4, 4, 3))
        self.assertEqual(b["quaternion"].shape, (4, 4, 4))
        self.assertEqual(b["linear_velocity"].shape, (4, 4, 3))
        self.assertTrue(np.isnan(b["position"][0, Part.wheel_left.value]).all())  # no wheel bodies
        self.assertFalse(np.isnan(b["position"][3]).any())
        one = w.body(3, Part.short_part)
        np.testing.assert_array_equal(b["position"][3, 1], one.position)
        np.testing.assert_array_equal(b["quaternion"][3, 1], one.quaternion)
        np.testing.assert_allclose(np.linalg.norm(b["quaternion"][3], axis=1), 1, atol=1e-9)
        self.assertEqual(w.joint_angles().shape, (4, 2))
        self.assertEqual(w.joint_angles()[1, 0], w.joint_angle(1, 0))

    def test_observations_and_dock_graph(self):
        w = chain()
        w.step(5)
        o = w.observations()
        self.assertEqual(o["joint_angle"].shape, (3, 2))
        self.assertEqual(o["touches_ground"].dtype, np.bool_)
        self.assertEqual(o["neighbour"].shape, (3, 8))
        self.assertEqual(o["neighbour"][1, Face.long_rear.value], 0)
        self.assertEqual(o["neighbour"][1, Face.short_front.value], 2)
        self.assertEqual(o["neighbour"][0, Face.long_rear.value], -1)
        np.testing.assert_array_equal(o["mode"], [2, 2, 2])
        one = w.observation(1)
        self.assertEqual(one.neighbour(Face.short_front), 2)
        np.testing.assert_array_equal(one.gravity(), o["gravity"][1])
        g = w.dock_graph()
        np.testing.assert_array_equal(g["edges"], [[0, Face.short_front.value, 1, Face.long_rear.value],
                                                   [1, Face.short_front.value, 2, Face.long_rear.value]])
        self.assertEqual(g["groups"], [[0, 1, 2]])
        self.assertEqual(g["metrics"]["components"], 1)
        self.assertEqual(w.metrics()["docks"], 2)
        with self.assertRaises(ValueError):
            w.attach(0, Face.short_front, 2, Face.short_top)  # a face taken

    def test_save_and_load_continue_bit_for_bit(self):
        d = scratch("world_save")
        s = modloco.Scenario({"assembly.modules": 4, "world.arena_radius": 0.2})
        w = modloco.World(s)
        for i in range(4):
            w.add_module(-0.1 + 0.066 * i, 0.0, 0.3 * i, wander_seed=10 + i)
        w.step(200)
        path = os.path.join(d, "world.json")
        w.save(path)
        loaded = modloco.World.load(path, s)
        self.assertEqual(loaded.time, w.time)
        w.step(300)
        loaded.step(300)
        np.testing.assert_array_equal(w.bodies()["position"], loaded.bodies()["position"])
        w.save(os.path.join(d, "a.json"))
        loaded.save(os.path.join(d, "b.json"))
        self.assertEqual(read(os.path.join(d, "a.json")), read(os.path.join(d, "b.json")))

    def test_a_broken_world_file_names_the_field(self):
        d = scratch("world_bad")
        path = write(os.path.join(d, "w.json"), '{"format": "modloco-world", "version": 1}')
        with self.assertRaises(modloco.WorldFileError) as c:
            modloco.World.load(path)
        self.assertIsInstance(c.exception, ValueError)
        self.assertTrue(c.exception.field)
        self.assertIn(path, str(c.exception))


if __name__ == "__main__":
    unittest.main()
