# tests for sim/sensors
