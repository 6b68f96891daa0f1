// Benchmarks of the control area (filled by its owner).
