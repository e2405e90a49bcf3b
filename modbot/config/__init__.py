"""Run configurations: shipped defaults (paper Table III) and strict validation."""

from modbot.config.schema import (
    ALGORITHMS,
    EvaluationConfig,
    RunConfig,
    default_config,
    read_config_file,
    resolve_config,
)

__all__ = ["ALGORITHMS", "EvaluationConfig", "RunConfig", "default_config", "read_config_file", "resolve_config"]
