# tests for image
