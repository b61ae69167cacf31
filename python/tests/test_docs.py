"""help() explains every call: each public function, class, method and property of modloco has a docstring
beyond its signature."""
import inspect
import unittest

import modloco


def explained(doc):
    # pybind11 puts the signature on the first line; what follows is ours
    lines = [l for l in (doc or "").splitlines() if l.strip()]
    return len(lines) >= 2 or (len(lines) == 1 and "(" not in lines[0].split(" ")[0])


class DocsTest(unittest.TestCase):
    def test_every_public_call_is_explained(self):
        missing = []
        for name in modloco.__all__:
            obj = getattr(modloco, name)
            if name == "__version__":
                continue
            if not (obj.__doc__ or "").strip():
                missing.append(name)
            if not inspect.isclass(obj) or hasattr(obj, "__members__"):
                continue  # enums: their values are listed in the class's own doc
            for attr, member in vars(obj).items():
                if attr.startswith("_") and attr != "__init__":
                    continue
                if isinstance(member, property):
                    if not (member.__doc__ or "").strip():
                        missing.append(f"{name}.{attr}")
                elif callable(member) and not explained(member.__doc__):
                    missing.append(f"{name}.{attr}")
        self.assertEqual(missing, [])

    def test_units_are_given_for_the_world(self):
        doc = modloco.World.bodies.__doc__
        for unit in ("(m)", "(m/s)", "(rad/s)"):
            self.assertIn(unit, doc)


if __name__ == "__main__":
    unittest.main()
