"""`modbot --help`, every `modbot COMMAND --help` and argument errors import nothing heavy.

One interpreter runs them all (argparse's SystemExit caught) and then prints every module
it has imported: the union must hold none of the heavy stacks, so each one alone holds
none. Timing is measured in benchmarks/startup.py, never asserted here.
"""

from __future__ import annotations

import json
import subprocess
import sys

from modbot.cli.main import build_parser
from modbot.cli.parsing import command_parsers

#: What `--help` must not load: the simulator, the recorder, the plotting and statistics
#: stacks, the cluster stack, image and video codecs, the viewer's windowing, the search.
HEAVY = (
    "mujoco",
    "rerun",
    "matplotlib",
    "scipy",
    "statsmodels",
    "dask",
    "distributed",
    "PIL",
    "av",
    "glfw",
    "deap",
    "serial",
    "dynamixel_sdk",
)

WRAPPER = """
import json, sys
from modbot.cli.main import main
for argv in json.loads(sys.argv[1]):
    try:
        main(argv)
    except SystemExit:
        pass
print("MODULES " + json.dumps(sorted(sys.modules)))
"""


def _argvs() -> list[list[str]]:
    helps = [["--help"]] + [[*name.split(), "--help"] for name in command_parsers(build_parser())]
    errors = [
        ["frobnicate"],
        ["evolve", "--algorithm", "nope"],
        ["evolve", "--evaluations", "many"],
        ["video"],
        ["view", "--speed", "fast"],
        ["config", "show", "nope"],
        ["servos", "move", "--port", "/dev/null"],
        ["assemble"],
        ["report"],
    ]
    return helps + errors


def test_help_and_argument_errors_import_nothing_heavy() -> None:
    argvs = _argvs()
    assert len(argvs) > 25  # every command and sub-action is in there
    proc = subprocess.run(
        [sys.executable, "-c", WRAPPER, json.dumps(argvs)], capture_output=True, text=True, timeout=120, check=False
    )
    assert proc.returncode == 0, proc.stderr
    line = next(ln for ln in proc.stdout.splitlines() if ln.startswith("MODULES "))
    modules = json.loads(line.removeprefix("MODULES "))
    loaded = sorted({m.split(".")[0] for m in modules} & set(HEAVY))
    assert not loaded, f"--help / argument errors imported {loaded}"
    assert "modbot.cli.video" in modules and "usage: modbot video" in proc.stdout + proc.stderr
    # the errors were real argparse errors, not crashes
    assert "Traceback" not in proc.stderr
    assert "invalid choice: 'nope'" in proc.stderr and "the following arguments are required" in proc.stderr
