"""scripts/bench_report.py's modules: paper (constants), running, data, plots, markdown."""
