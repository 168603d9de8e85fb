# tests for sim/world
