"""Benchmark analysis in the field's conventions (COCO, IOHprofiler): fixed-target runtimes,
paired tests over seeds, and the IOHprofiler export. See docs/report.md, "Benchmark"."""
