"""The Python blocks of docs/tutorial.md, in order, run as one script in an empty folder: the tutorial cannot rot."""
import os
import re
import subprocess
import sys
import unittest

from helpers import SOURCE, scratch


class TutorialTest(unittest.TestCase):
    def test_every_python_block_runs(self):
        with open(os.path.join(SOURCE, "docs", "tutorial.md")) as f:
            blocks = re.findall(r"^```python\n(.*?)^```", f.read(), re.S | re.M)
        self.assertGreaterEqual(len(blocks), 4)
        d = scratch("tutorial")
        script = os.path.join(d, "tutorial.py")
        with open(script, "w") as f:
            f.write("\n".join(blocks))
        r = subprocess.run([sys.executable, script], cwd=d, capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("docks", r.stdout)


if __name__ == "__main__":
    unittest.main()
