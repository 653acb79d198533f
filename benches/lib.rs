//! Shared workloads for ardet's criterion benchmarks (the paper workload of DESIGN §8).
