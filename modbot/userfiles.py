"""Reading the files users hand to modbot (genomes, configs, robot files, bench configs):
every failure becomes one line of the caller's error type that names the file."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from modbot.errors import ModbotError


def read_user_file(path: str | Path, what: str, error: type[ModbotError]) -> str:
    """The text of a user file; `error(f"{path}: no such {what}")` and friends otherwise."""
    p = Path(path)
    try:
        return p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise error(f"{p}: no such {what}") from None
    except IsADirectoryError:
        raise error(f"{p}: is a folder, not a {what}") from None
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        raise error(f"{p}: cannot read {what} ({reason})") from None


def parse_yaml(text: str, source: str, error: type[ModbotError]) -> Any:
    """YAML through yaml.safe_load only (no object tags); a syntax error names its line."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise error(f"{source}: not valid YAML{where}") from None
    except RecursionError:
        raise error(f"{source}: not valid YAML (nested too deeply)") from None
