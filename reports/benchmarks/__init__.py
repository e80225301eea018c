"""Speed and quality benchmarks, run one case after another so that timings stay comparable."""
