// Benchmarks of the scenario area (filled by its owner).
