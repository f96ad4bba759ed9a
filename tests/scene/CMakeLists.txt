# tests for scene
