"""On-robot tuning of a built robot's wave controller with CMA-ES (`modbot tune`, docs/tuning.md)."""
