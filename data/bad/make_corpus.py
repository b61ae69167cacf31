#!/usr/bin/env python3
"""Regenerates the JSON members of the bad-input corpus from data/groups/chain4.json (each one valid but for a
single defect). The TOML members are written by hand. Run from the repository root: python3 data/bad/make_corpus.py"""
import copy
import json
import os
import re

here = os.path.dirname(os.path.abspath(__file__))
good = json.load(open(os.path.join(here, "..", "groups", "chain4.json")))


def dump(name, doc):
    with open(os.path.join(here, name), "w") as f:
        f.write(json.dumps(doc, indent=1, sort_keys=True) + "\n")


def variant(name, edit):
    d = copy.deepcopy(good)
    edit(d)
    dump(name, d)


def setitem(path, value):
    def edit(d):
        *head, last = path
        for k in head:
            d = d[k]
        d[last] = value
    return edit


variant("world-duplicate-id.json", setitem(["modules", 2, "id"], 1))
variant("world-face-docked-twice.json",
        lambda d: d["docks"].append(copy.deepcopy(d["docks"][0]) | {"b": {"face": "long_front", "module": 3}}))
variant("world-dock-missing-module.json", setitem(["docks", 1, "b", "module"], 9))
variant("world-dock-to-itself.json", setitem(["docks", 0, "b", "module"], 0))
variant("world-unknown-face.json", setitem(["docks", 0, "a", "face"], "long_left"))
variant("world-wrong-type.json", setitem(["modules", 1, "legs"], "no"))
variant("world-negative-time.json", setitem(["time"], -1.0))
variant("world-negative-steps.json", setitem(["steps"], -5))
variant("world-huge-position.json", setitem(["modules", 0, "bodies", "long", "pos"], [1e300, 0.0, 0.02]))
variant("world-not-unit-quat.json", setitem(["modules", 3, "bodies", "short", "quat"], [2.0, 0.0, 0.0, 0.0]))
variant("world-mode-out-of-range.json", setitem(["modules", 0, "mode"], 7))
variant("world-version-2.json", setitem(["version"], 2))
variant("world-missing-field.json", lambda d: d["modules"][2].pop("wander"))
variant("world-unknown-key.json", setitem(["modules", 0, "legz"], False))
variant("world-unknown-top-key.json", setitem(["explode"], True))
variant("world-dock-in-future.json", setitem(["docks", 2, "time"], 5.0))
variant("world-no-modules.json", lambda d: d.update(modules=[], docks=[]))
variant("world-target-past-limit.json", setitem(["modules", 1, "target", 0], 2.5))


# poses as src/physics keeps them: quaternions (w, x, y, z); relative(base, p) is p in base's frame
def qmul(a, b):
    return [a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
            a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
            a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
            a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]]


def relative(base, p):
    ib = [base["quat"][0], -base["quat"][1], -base["quat"][2], -base["quat"][3]]
    d = [p["pos"][i] - base["pos"][i] for i in range(3)]
    pos = qmul(qmul(ib, [0.0] + d), base["quat"])[1:]
    return {"pos": pos, "quat": qmul(ib, p["quat"])}


# a ring: a fourth dock closing the chain, its rel as the bodies stand (so the loader takes it, and the group's
# tree check is what refuses it)
variant("world-ring.json", lambda d: d["docks"].append(
    {"a": {"face": "long_top", "module": 0}, "b": {"face": "long_top", "module": 3},
     "rel": relative(d["modules"][0]["bodies"]["long"], d["modules"][3]["bodies"]["long"]), "time": 0.0}))
variant("world-negative-mode-time.json", setitem(["modules", 2, "mode_time"], -1.0))
variant("world-rng-all-zero.json", setitem(["modules", 0, "wander", "rng"], [0, 0, 0, 0]))
variant("world-dock-rel-off.json", lambda d: d["docks"][1]["rel"]["pos"].__setitem__(
    0, d["docks"][1]["rel"]["pos"][0] + 0.9))
variant("world-dock-rel-turned.json", setitem(["docks", 2, "rel", "quat"], [0.0, 0.0, 0.0, 1.0]))

# numbers JSON cannot carry (NaN) or that overflow a double (1e999): textual edits of a valid file
text = json.dumps(good, indent=1, sort_keys=True) + "\n"
with open(os.path.join(here, "world-nan.json"), "w") as f:
    f.write(re.sub(r'"mode_time": [^,\n]*', '"mode_time": NaN', text, count=1))
with open(os.path.join(here, "world-overflow.json"), "w") as f:
    f.write(re.sub(r'"mode_time": [^,\n]*', '"mode_time": 1e999', text, count=1))
with open(os.path.join(here, "world-duplicate-key.json"), "w") as f:
    f.write(re.sub(r'"mode_time": ([^,\n]*)', r'"mode_time": \1, "mode_time": 5.0', text, count=1))
with open(os.path.join(here, "world-truncated.json"), "w") as f:
    f.write(text[: len(text) * 2 // 3])
with open(os.path.join(here, "world-non-utf8.json"), "wb") as f:
    f.write(text.replace('"explosion": ""', '"explosion": "\xff\xfe"').encode("latin-1"))
open(os.path.join(here, "world-empty.json"), "w").close()
with open(os.path.join(here, "world-array.json"), "w") as f:
    f.write("[1, 2, 3]\n")

# best.json for `modloco evaluate`: the shape modloco optimise writes, each with one defect
best = {"algo": "random", "seed": 1, "fitness": 0.0, "info": "", "genes": [0.5] * 24,
        "meta": {"group": "data/groups/chain4.json", "encoding": "harmonic",
                 "config": "[locomotion]\neval_time = 2.0\n"}}
dump("best-genes-count.json", best | {"genes": [0.5] * 23})
dump("best-genes-string.json", best | {"genes": [0.5] * 23 + ["wide"]})
dump("best-genes-out-of-box.json", best | {"genes": [0.5] * 23 + [1e6]})
dump("best-no-genes.json", {k: v for k, v in best.items() if k != "genes"})
dump("best-unknown-encoding.json", best | {"meta": best["meta"] | {"encoding": "legs"}})
dump("best-bad-config.json", best | {"meta": best["meta"] | {"config": "[locomotion]\neval_tme = 2.0\n"}})
dump("best-missing-group.json", best | {"meta": best["meta"] | {"group": "data/bad/no-such-group.json"}})
dump("best-meta-not-object.json", best | {"meta": "chain4"})
dump("best-genes-not-array.json", best | {"genes": 0.5})
with open(os.path.join(here, "best-array.json"), "w") as f:
    f.write("[0.5, 0.5]\n")
with open(os.path.join(here, "best-overflow.json"), "w") as f:
    f.write(json.dumps(best | {"genes": [0.5] * 23}, sort_keys=True).replace("0.5]", "0.5, 1e999]", 1) + "\n")
with open(os.path.join(here, "best-duplicate-key.json"), "w") as f:  # a valid best.json but for "fitness" twice
    f.write(json.dumps(best, sort_keys=True).replace('"fitness": 0.0', '"fitness": 0.0, "fitness": 9.0', 1) + "\n")

# resumable optimisation folders with one field of the checkpoint's best damaged (the archive and its check are
# left alone): made from opt-run, the folder of `modloco optimise --group data/groups/chain4.json --algo random
# --budget 20s --seed 1`
def checkpoint_variant(name, edit):
    src, dst = os.path.join(here, "opt-run"), os.path.join(here, name)
    os.makedirs(dst, exist_ok=True)
    for f in ("best.json", "log.csv"):
        with open(os.path.join(src, f), "rb") as a, open(os.path.join(dst, f), "wb") as b:
            b.write(a.read())
    ck = json.load(open(os.path.join(src, "checkpoint")))
    edit(ck)
    with open(os.path.join(dst, "checkpoint"), "w") as f:
        f.write(json.dumps(ck, indent=1, sort_keys=True) + "\n")


checkpoint_variant("opt-checkpoint-best-genes-count", lambda c: c["best"]["genes"].pop())
checkpoint_variant("opt-checkpoint-best-gene-outside", lambda c: c["best"]["genes"].__setitem__(5, 1.5))
checkpoint_variant("opt-checkpoint-best-fitness-1e308", lambda c: c["best"].update(fitness=1e308))
checkpoint_variant("opt-checkpoint-unknown-field", lambda c: c.update(bestt=c["best"]))
