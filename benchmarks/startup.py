"""How fast `modbot` answers: --help, a command's --help and an argument error, against
`python -c pass`, measured side by side in one run (the median of several tries each), and
the modules `python -X importtime -m modbot --help` spends the most time in.

The issue's target: `modbot --help` within 0.3 s where `python -c pass` takes 0.02 s.

    python benchmarks/startup.py [--tries 7]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

CASES: dict[str, list[str]] = {
    "python -c pass": ["-c", "pass"],
    "modbot --help": ["-m", "modbot", "--help"],
    "modbot video --help": ["-m", "modbot", "video", "--help"],
    "modbot evolve (argument error)": ["-m", "modbot", "evolve", "--algorithm", "nope"],
    "import modbot.cli.main only": ["-c", "import modbot.cli.main"],
}


def wall_time(args: list[str], tries: int) -> float:
    times = []
    for _ in range(tries):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, *args], capture_output=True, check=False)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def top_imports(n: int = 8) -> list[tuple[float, str]]:
    """(cumulative ms, module) of the slowest top-level imports of `modbot --help`."""
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "modbot", "--help"], capture_output=True, text=True, check=False
    )
    rows = []
    for line in proc.stderr.splitlines():
        if not line.startswith("import time:") or "|" not in line:
            continue
        _, cumulative, name = (part.strip() for part in line.removeprefix("import time:").split("|"))
        if cumulative.isdigit() and not name.startswith(" "):
            rows.append((int(cumulative) / 1000.0, name.strip()))
    return sorted(rows, reverse=True)[:n]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tries", type=int, default=7, help="runs per case (default 7)")
    args = parser.parse_args()
    base = wall_time(CASES["python -c pass"], args.tries)
    print(f"{'case':<34} {'wall (s)':>9} {'x python -c pass':>17}")
    for name, argv in CASES.items():
        t = base if name == "python -c pass" else wall_time(argv, args.tries)
        print(f"{name:<34} {t:>9.3f} {t / base:>17.1f}")
    print("\nslowest imports of `python -X importtime -m modbot --help` (cumulative ms):")
    for ms, name in top_imports():
        print(f"  {ms:8.1f}  {name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
