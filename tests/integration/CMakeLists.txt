# tests for integration/
