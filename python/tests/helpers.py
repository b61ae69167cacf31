"""Shared by the Python tests: the command line built beside the module, and scratch folders under the build."""
import os
import shutil
import subprocess
import tempfile

CLI = os.environ.get("MODLOCO_CLI", "")
SOURCE = os.environ.get("MODLOCO_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
TMP = os.environ.get("MODLOCO_TEST_TMP", tempfile.gettempdir())


def scratch(name):
    """an empty folder for one test, under the build tree (left for inspection after a failure)"""
    path = os.path.join(TMP, name)
    shutil.rmtree(path, ignore_errors=True)
    os.makedirs(path)
    return path


def cli(*args, check=True):
    """run the command line; returns the CompletedProcess (text)"""
    if not CLI:
        raise RuntimeError("MODLOCO_CLI is not set (ctest sets it to the modloco binary)")
    return subprocess.run([CLI, *args], capture_output=True, text=True, check=check)


def read(path):
    with open(path, "rb") as f:
        return f.read()


def write(path, text):
    """write a small input file; returns its path"""
    with open(path, "w") as f:
        f.write(text)
    return path
