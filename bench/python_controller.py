"""The cost of a controller written in Python (docs/python.md): a 3-module chain stepped with no controller, with a
C++-side setter once per step batch, and with a Python Controller whose act() runs every step for every module.

    PYTHONPATH=build/python python3 bench/python_controller.py [--steps N]

Prints the wall seconds per physics step of each and the extra cost per act() call (the Python one minus the bare
world, divided by the calls). Wall-clock numbers: run it on an idle machine, best of --repeat runs.
"""
import argparse
import math
import time

import modloco
from modloco import Face, Mode


def chain():
    w = modloco.World({"dock.enabled": False})
    for i in range(3):
        w.add_module(0.07 * i, 0, 0, legs=False, mode=Mode.external)
    w.attach(0, Face.short_front, 1, Face.long_rear)
    w.attach(1, Face.short_front, 2, Face.long_rear)
    return w


class Empty(modloco.Controller):
    def act(self, obs, controls):
        pass


class Wave(modloco.Controller):
    def act(self, obs, controls):
        controls.target = (0.3 * math.sin(2 * math.pi * (obs.time - 0.25 * obs.module)), 0.0)
        controls.passive = False


def best_of(repeat, steps, setup):
    best = math.inf
    for _ in range(repeat):
        w = setup()
        t0 = time.perf_counter()
        w.step(steps)
        best = min(best, time.perf_counter() - t0)
    return best / steps


def with_controller(cls):
    def setup():
        w = chain()
        c = cls()
        for m in range(3):
            w.set_controller(m, c)
        return w
    return setup


def setters():
    w = chain()
    for m in range(3):
        w.set_passive(m, False)
        w.set_joint_target(m, 0, 0.3)
    return w


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    bare = best_of(a.repeat, a.steps, setters)
    empty = best_of(a.repeat, a.steps, with_controller(Empty))
    wave = best_of(a.repeat, a.steps, with_controller(Wave))
    print(f"modloco {modloco.__version__}, {a.steps} steps of a 3-module chain, best of {a.repeat}")
    print(f"setters only (all C++):        {bare * 1e6:8.2f} us/step")
    print(f"Python controller, empty act:  {empty * 1e6:8.2f} us/step  (+{(empty - bare) / 3 * 1e6:.2f} us/call)")
    print(f"Python controller, sine wave:  {wave * 1e6:8.2f} us/step  (+{(wave - bare) / 3 * 1e6:.2f} us/call)")


if __name__ == "__main__":
    main()
