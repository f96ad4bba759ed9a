# tests/trace: filled in by its owner
