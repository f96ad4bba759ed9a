# tests for gpu
