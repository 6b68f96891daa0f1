// Benchmarks of the plant area (filled by its owner).
