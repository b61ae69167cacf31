"""A controller written in Python drives a 3-module chain, as the C++ one of tests/library does."""
import math
import unittest

import modloco
from modloco import Face, Mode
from test_world import chain


class Wave(modloco.Controller):
    """the travelling wave of docs/library.md: the middle module swings twice as far as an end"""

    def __init__(self):
        modloco.Controller.__init__(self)
        self.calls = 0
        self.order = []
        self.last = {}
        self.peak_torque = 0.0

    @staticmethod
    def target(module, middle, t):
        return (0.4 if middle else 0.2) * math.sin(2 * math.pi * (t - 0.25 * module))

    def act(self, obs, controls):
        self.calls += 1
        self.order.append(obs.module)
        middle = obs.neighbour(Face.long_rear) >= 0 and obs.neighbour(Face.short_front) >= 0
        controls.target = (self.target(obs.module, middle, obs.time), 0.0)
        controls.passive = False
        self.last[obs.module] = controls.target[0]
        self.peak_torque = max(self.peak_torque, abs(obs.motor_torque(0)))


class ControllerTest(unittest.TestCase):
    def test_python_controller_drives_a_chain(self):
        w = chain()
        wave = Wave()
        for m in range(3):
            w.set_controller(m, wave)
        w.step(2000)
        self.assertEqual(wave.calls, 3 * 2000)
        self.assertEqual(wave.order[:6], [0, 1, 2, 0, 1, 2])
        self.assertGreater(wave.peak_torque, 0)
        # the joint follows the Python target: within 0.1 rad of the last one, and it swung (not stuck at 0)
        self.assertLess(abs(w.joint_angle(1, 0) - wave.last[1]), 0.1)
        self.assertGreater(abs(wave.last[1]), 0.05)

    def test_the_same_run_twice_is_identical(self):
        runs = []
        for _ in range(2):
            w = chain()
            wave = Wave()
            for m in range(3):
                w.set_controller(m, wave)
            w.step(500)
            runs.append(w.bodies()["position"].tobytes())
        self.assertEqual(runs[0], runs[1])

    def test_only_mode_2_is_driven_and_the_world_keeps_the_controller(self):
        w = chain(mode=Mode.switching)
        w.set_controller(0, Wave())  # no other reference: the world keeps it alive
        w.step(10)
        w.set_mode(0, Mode.external)
        w.step(10)
        import gc
        gc.collect()
        w.step(10)  # would call a dead Python object if the world did not hold it

    def test_an_exception_in_act_reaches_the_caller(self):
        class Broken(modloco.Controller):
            def act(self, obs, controls):
                raise RuntimeError("broken controller")

        w = chain()
        w.set_controller(0, Broken())
        with self.assertRaisesRegex(RuntimeError, "broken controller"):
            w.step(1)


if __name__ == "__main__":
    unittest.main()
