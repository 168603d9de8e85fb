# tests for hw/
